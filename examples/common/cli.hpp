// SPDX-License-Identifier: MIT
// Command-line walking shared by the example tools: options with values,
// --help, and one-line errors with a non-zero exit.
#ifndef FPGRAY_EXAMPLES_CLI_HPP
#define FPGRAY_EXAMPLES_CLI_HPP

#include <cstdio>
#include <cstdlib>
#include <string>

namespace fpgex {

class Cli {
public:
    Cli(int argc, char **argv, const char *tool, const char *usage, int fail_status = 1)
        : argc_(argc), argv_(argv), tool_(tool), usage_(usage), status_(fail_status)
    {
    }
    // Move to the next option; false when there is none. Handles --help.
    bool next()
    {
        if (++i_ >= argc_)
            return false;
        opt_ = argv_[i_];
        if (opt_ == "--help" || opt_ == "-h") {
            std::fputs(usage_, stdout);
            std::exit(0);
        }
        return true;
    }
    const std::string &opt() const { return opt_; }
    bool is(const char *name) const { return opt_ == name; }
    // The current option's value.
    const char *value()
    {
        if (i_ + 1 >= argc_)
            die(opt_ + " needs a value (see --help)");
        return argv_[++i_];
    }
    [[noreturn]] void unknown() const { die("unknown option " + opt_ + " (see --help)"); }
    [[noreturn]] void die(const std::string &msg) const
    {
        std::fprintf(stderr, "%s: %s\n", tool_, msg.c_str());
        std::exit(status_);
    }

private:
    int argc_;
    char **argv_;
    const char *tool_, *usage_;
    int status_;
    int i_ = 0;
    std::string opt_;
};

}  // namespace fpgex

#endif
