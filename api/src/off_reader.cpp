// SPDX-License-Identifier: MIT
// Object File Format (Geomview OFF) input, the library's own (docs/api.md,
// "Mesh files").
//
// Why not assimp: Debian's assimp 5.2.5 dies with SIGSEGV on a malformed OFF
// file (tests/fuzz/findings/mesh_loader-assimp-off-segv). As in the PLY
// reader, the counts of the header are checked against the bytes left
// before any loop or allocation, and every refusal names its line.
//
// Line based, as Geomview writes it: the keyword line, the counts line
// (vertices, faces, edges; may follow the keyword on its line), one vertex
// per line (x y z, then whatever the ST/C/N prefixes add, skipped), one face
// per line (n, n vertex indices, then an optional colour, skipped). '#'
// starts a comment, blank lines are skipped.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "mesh_readers.hpp"

namespace fpgray {
namespace detail {
namespace {

class Lines {
public:
    Lines(const std::string &path, const std::string &data) : path_(path), data_(data) {}

    // The next line with something on it, split at blanks; false at the end.
    bool next(std::vector<std::string> &tok)
    {
        tok.clear();
        while (tok.empty()) {
            if (pos_ >= data_.size())
                return false;
            size_t nl = data_.find('\n', pos_);
            if (nl == std::string::npos)
                nl = data_.size();
            ++line_;
            const char *p = data_.data() + pos_, *end = data_.data() + nl;
            pos_ = nl < data_.size() ? nl + 1 : nl;
            while (p < end && *p != '#') {
                while (p < end && (*p == ' ' || *p == '\t' || *p == '\r'))
                    ++p;
                const char *b = p;
                while (p < end && *p != ' ' && *p != '\t' && *p != '\r' && *p != '#')
                    ++p;
                if (p > b)
                    tok.emplace_back(b, p);
            }
        }
        return true;
    }

    size_t remaining() const { return data_.size() - pos_; }

    [[noreturn]] void fail(const std::string &why) const
    {
        mesh_fail(path_, "line " + std::to_string(line_) + ": " + why);
    }

    uint64_t count(const std::string &s, const char *what) const
    {
        if (s.empty() || s.size() > 10 || s.find_first_not_of("0123456789") != std::string::npos)
            fail(std::string("the ") + what + " count '" + s +
                 "' is not a number of at most 10 digits");
        return std::stoull(s);
    }

    float coordinate(const std::string &s) const
    {
        char *end = nullptr;
        const float v = std::strtof(s.c_str(), &end);
        if (end == s.c_str() || *end)
            fail("'" + s + "' is not a number");
        if (!std::isfinite(v))
            fail("vertex coordinate " + s + " is not a finite float");
        return v;
    }

    int64_t integer(const std::string &s) const
    {
        char *end = nullptr;
        errno = 0;
        const long long v = std::strtoll(s.c_str(), &end, 10);
        if (end == s.c_str() || *end || errno == ERANGE)
            fail("'" + s + "' is not an integer");
        return v;
    }

private:
    const std::string &path_;
    const std::string &data_;
    size_t pos_ = 0;
    size_t line_ = 0;
};

// "OFF" with Geomview's optional prefixes, in their order: ST C N 4 n.
void check_keyword(const Lines &in, const std::string &kw)
{
    std::string rest = kw;
    for (const char *prefix : {"ST", "C", "N"})
        if (rest.compare(0, std::string(prefix).size(), prefix) == 0 && rest != "OFF")
            rest = rest.substr(std::string(prefix).size());
    if (rest == "4OFF" || rest == "nOFF")
        in.fail("'" + kw + "': only three-dimensional OFF files are meshes for the card");
    if (rest != "OFF")
        in.fail("not an OFF file (the first line is '" + kw + "', not OFF)");
}

}  // namespace

Mesh load_off(const std::string &path)
{
    const std::string data = read_mesh_file(path);
    Lines in(path, data);
    std::vector<std::string> tok;
    if (!in.next(tok))
        mesh_fail(path, "not an OFF file (empty)");
    check_keyword(in, tok[0]);
    tok.erase(tok.begin());
    if (!tok.empty() && tok[0] == "BINARY")
        in.fail("binary OFF files are not read, only ASCII ones");
    if (tok.empty() && !in.next(tok))
        mesh_fail(path, "the OFF file ends before its counts line");
    if (tok.size() < 2 || tok.size() > 3)
        in.fail("the counts line must be 'VERTICES FACES [EDGES]'");
    const uint64_t nv = in.count(tok[0], "vertex");
    const uint64_t nf = in.count(tok[1], "face");
    // a vertex line takes at least 6 bytes ("0 0 0\n"), a face 8 ("3 0 1 2\n")
    if (nv * 6 + nf * 8 > in.remaining())
        in.fail("the file is too short for " + std::to_string(nv) + " vertices and " +
                std::to_string(nf) + " faces");
    if (nv > UINT32_MAX)
        in.fail("more vertices than 32-bit indices can name");

    Mesh m;
    m.parts.push_back("");
    m.positions.reserve(size_t(nv) * 3);
    for (uint64_t v = 0; v < nv; ++v) {
        if (!in.next(tok))
            mesh_fail(path, "the file ends at vertex " + std::to_string(v) + " of " +
                                std::to_string(nv));
        if (tok.size() < 3)
            in.fail("vertex " + std::to_string(v) + " needs three coordinates");
        for (int k = 0; k < 3; ++k)
            m.positions.push_back(in.coordinate(tok[size_t(k)]));
    }
    std::vector<uint32_t> poly;
    for (uint64_t f = 0; f < nf; ++f) {
        if (!in.next(tok))
            mesh_fail(path, "the file ends at face " + std::to_string(f) + " of " +
                                std::to_string(nf));
        const int64_t n = in.integer(tok[0]);
        if (n < 3)
            in.fail("face " + std::to_string(f) + " has " + std::to_string(n) +
                    " vertices: lines and points are not surfaces");
        if (uint64_t(n) > tok.size() - 1)
            in.fail("face " + std::to_string(f) + " announces " + std::to_string(n) +
                    " vertices and lists " + std::to_string(tok.size() - 1));
        poly.clear();
        for (int64_t k = 1; k <= n; ++k) {
            const int64_t vi = in.integer(tok[size_t(k)]);
            if (vi < 0 || uint64_t(vi) >= nv)
                in.fail("face " + std::to_string(f) + " names vertex " + std::to_string(vi) +
                        " of " + std::to_string(nv));
            poly.push_back(uint32_t(vi));
        }
        add_fan(m, poly.data(), poly.size(), 0, uint32_t(f));
    }
    return m;
}

}  // namespace detail
}  // namespace fpgray
