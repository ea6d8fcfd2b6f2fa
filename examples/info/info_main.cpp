// SPDX-License-Identifier: MIT
// fpgray-info: the FPGRay cards on this machine, found with libpci: PCI
// address, IDs, BARs, MSI, the bound driver, the /dev node, and what the
// driver reports (functions, RAM, resets).
#include <dirent.h>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <unistd.h>

extern "C" {
#include <pci/pci.h>
}

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "fpgray/hw.h"
#include "fpgray/ioctl.h"

namespace {

const char kUsage[] =
    "usage: fpgray-info [--json] [--sysfs DIR]\n"
    "List FPGRay cards (PCI %04x:%04x): address, BARs, driver, /dev node, and the\n"
    "card's functions, RAM size and reset count from the driver.\n\n"
    "  --json       machine-readable output\n"
    "  --sysfs DIR  read PCI devices from DIR instead of /sys/bus/pci (for tests)\n";

struct Card {
    std::string addr, driver, node;
    unsigned vendor = 0, device = 0, revision = 0, irq = 0;
    bool msi = false;
    std::vector<std::pair<unsigned long long, unsigned long long>> bars;  // base, size
    bool have_info = false;
    fpgray_info info{};
    std::string info_error;
};

std::string dev_node(const std::string &sysfs, const std::string &addr)
{
    const std::string dir = sysfs + "/devices/" + addr + "/fpgray";
    DIR *d = opendir(dir.c_str());
    if (!d)
        return "";
    std::string node;
    while (dirent *e = readdir(d))
        if (std::strncmp(e->d_name, "fpgray", 6) == 0)
            node = std::string("/dev/") + e->d_name;
    closedir(d);
    return node;
}

std::string json_escape(const std::string &s)
{
    std::string o;
    for (char c : s) {
        if (c == '"' || c == '\\')
            o += '\\';
        o += c;
    }
    return o;
}

}  // namespace

int main(int argc, char **argv)
{
    bool json = false;
    std::string sysfs = "/sys/bus/pci";
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--json") {
            json = true;
        } else if (a == "--sysfs" && i + 1 < argc) {
            sysfs = argv[++i];
        } else if (a == "--help" || a == "-h") {
            std::printf(kUsage, FPG_PCI_VENDOR_ID, FPG_PCI_DEVICE_ID);
            return 0;
        } else {
            std::fprintf(stderr, "fpgray-info: unknown option %s (see --help)\n", a.c_str());
            return 2;
        }
    }

    pci_access *pacc = pci_alloc();
    pacc->method = PCI_ACCESS_SYS_BUS_PCI;
    pci_set_param(pacc, const_cast<char *>("sysfs.path"), const_cast<char *>(sysfs.c_str()));
    pci_init(pacc);
    pci_scan_bus(pacc);
    std::vector<Card> cards;
    for (pci_dev *d = pacc->devices; d; d = d->next) {
        pci_fill_info(d, PCI_FILL_IDENT | PCI_FILL_BASES | PCI_FILL_SIZES | PCI_FILL_IRQ |
                             PCI_FILL_CAPS | PCI_FILL_DRIVER | PCI_FILL_CLASS_EXT);
        if (d->vendor_id != FPG_PCI_VENDOR_ID || d->device_id != FPG_PCI_DEVICE_ID)
            continue;
        Card c;
        char addr[32];
        std::snprintf(addr, sizeof addr, "%04x:%02x:%02x.%d", d->domain, d->bus, d->dev, d->func);
        c.addr = addr;
        c.vendor = d->vendor_id;
        c.device = d->device_id;
        c.revision = d->rev_id;
        c.irq = unsigned(d->irq);
        c.msi = pci_find_cap(d, PCI_CAP_ID_MSI, PCI_CAP_NORMAL) != nullptr;
        for (int b = 0; b < 6; ++b)
            if (d->size[b])
                c.bars.emplace_back(d->base_addr[b] & PCI_ADDR_MEM_MASK, d->size[b]);
        if (const char *drv = pci_get_string_property(d, PCI_FILL_DRIVER))
            c.driver = drv;
        c.node = dev_node(sysfs, c.addr);
        if (!c.node.empty()) {
            int fd = open(c.node.c_str(), O_RDONLY | O_CLOEXEC);
            if (fd >= 0 && ioctl(fd, FPGRAY_IOC_INFO, &c.info) == 0)
                c.have_info = true;
            else
                c.info_error = c.node + ": " + std::strerror(errno);
            if (fd >= 0)
                close(fd);
        }
        cards.push_back(c);
    }
    pci_cleanup(pacc);

    if (json) {
        std::printf("{\"cards\": [");
        for (size_t i = 0; i < cards.size(); ++i) {
            const Card &c = cards[i];
            std::printf("%s\n  {\"address\": \"%s\", \"vendor\": \"0x%04x\", \"device\": \"0x%04x\", "
                        "\"revision\": %u, \"msi\": %s, \"irq\": %u, \"bars\": [",
                        i ? "," : "", c.addr.c_str(), c.vendor, c.device, c.revision,
                        c.msi ? "true" : "false", c.irq);
            for (size_t b = 0; b < c.bars.size(); ++b)
                std::printf("%s{\"base\": \"0x%llx\", \"size\": %llu}", b ? ", " : "",
                            c.bars[b].first, c.bars[b].second);
            std::printf("], \"driver\": %s, \"node\": %s", c.driver.empty() ? "null" : ("\"" + json_escape(c.driver) + "\"").c_str(),
                        c.node.empty() ? "null" : ("\"" + c.node + "\"").c_str());
            if (c.have_info)
                std::printf(", \"functions\": \"0x%x\", \"ram_bytes\": %llu, \"resets\": %u, "
                            "\"abi_version\": %u",
                            c.info.functions, (unsigned long long)c.info.ram_lines * 16,
                            c.info.resets, c.info.abi_version);
            std::printf("}");
        }
        std::printf("%s]}\n", cards.empty() ? "" : "\n");
        return 0;
    }
    if (cards.empty()) {
        std::printf("No FPGRay card found (no PCI device %04x:%04x).\n"
                    "Without a card, libfpgray uses the in-process card model (\"emu\").\n",
                    FPG_PCI_VENDOR_ID, FPG_PCI_DEVICE_ID);
        return 0;
    }
    for (const Card &c : cards) {
        std::printf("%s  FPGRay [%04x:%04x] rev %u, %s, irq %u\n", c.addr.c_str(), c.vendor,
                    c.device, c.revision, c.msi ? "MSI" : "no MSI", c.irq);
        for (size_t b = 0; b < c.bars.size(); ++b)
            std::printf("  BAR: 0x%llx, %llu KiB\n", c.bars[b].first, c.bars[b].second / 1024);
        if (c.driver.empty()) {
            std::printf("  driver: none bound (load it: insmod fpgray.ko)\n");
            continue;
        }
        std::printf("  driver: %s, device node %s\n", c.driver.c_str(),
                    c.node.empty() ? "(none)" : c.node.c_str());
        if (c.have_info)
            std::printf("  functions 0x%x, RAM %llu MiB, %u resets since power-up, ABI %u\n",
                        c.info.functions,
                        (unsigned long long)c.info.ram_lines * 16 / (1024 * 1024), c.info.resets,
                        c.info.abi_version);
        else if (!c.info_error.empty())
            std::printf("  cannot ask the driver: %s\n", c.info_error.c_str());
    }
    return 0;
}
