// SPDX-License-Identifier: MIT
// Stanford PLY input, the library's own (docs/api.md, "Mesh files").
//
// Why not assimp: Debian's assimp 5.2.5 crashes, leaks and loops on
// malformed PLY files (tests/fuzz/findings/, docs/reliability.md), and a
// renderer must be able to hand load_mesh() any file. This reader keeps one
// rule that makes that safe: every count a file announces is checked
// against the bytes still unread before anything is allocated or looped
// over, so a file can make it allocate and work only in proportion to its
// own size, and every refusal names the element, item and (ASCII) line.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "mesh_readers.hpp"

namespace fpgray {
namespace detail {
namespace {

enum class Scalar { I8, U8, I16, U16, I32, U32, F32, F64 };
enum class Format { Ascii, BinaryLE, BinaryBE };

struct ScalarName {
    const char *name;
    Scalar type;
};
// both the PLY 1.0 names and the sized names later writers use
const ScalarName kScalars[] = {
    {"char", Scalar::I8},    {"int8", Scalar::I8},     {"uchar", Scalar::U8},
    {"uint8", Scalar::U8},   {"short", Scalar::I16},   {"int16", Scalar::I16},
    {"ushort", Scalar::U16}, {"uint16", Scalar::U16},  {"int", Scalar::I32},
    {"int32", Scalar::I32},  {"uint", Scalar::U32},    {"uint32", Scalar::U32},
    {"float", Scalar::F32},  {"float32", Scalar::F32}, {"double", Scalar::F64},
    {"float64", Scalar::F64},
};

bool scalar_named(const std::string &s, Scalar &t)
{
    for (const auto &n : kScalars)
        if (s == n.name) {
            t = n.type;
            return true;
        }
    return false;
}

size_t scalar_size(Scalar t)
{
    switch (t) {
    case Scalar::I8:
    case Scalar::U8:
        return 1;
    case Scalar::I16:
    case Scalar::U16:
        return 2;
    case Scalar::I32:
    case Scalar::U32:
    case Scalar::F32:
        return 4;
    case Scalar::F64:
        return 8;
    }
    return 8;
}

bool is_integer(Scalar t) { return t != Scalar::F32 && t != Scalar::F64; }

// A double as the float the card stores: beyond float's range it is
// infinite (and refused as such), never an undefined conversion.
float to_float(double d)
{
    if (std::isfinite(d) && std::fabs(d) > double(std::numeric_limits<float>::max()))
        return d > 0 ? std::numeric_limits<float>::infinity()
                     : -std::numeric_limits<float>::infinity();
    return float(d);
}

void integer_range(Scalar t, int64_t &lo, int64_t &hi)
{
    switch (t) {
    case Scalar::I8: lo = -128, hi = 127; return;
    case Scalar::U8: lo = 0, hi = 255; return;
    case Scalar::I16: lo = -32768, hi = 32767; return;
    case Scalar::U16: lo = 0, hi = 65535; return;
    case Scalar::I32: lo = INT32_MIN, hi = INT32_MAX; return;
    default: lo = 0, hi = UINT32_MAX; return;
    }
}

struct Property {
    std::string name;
    bool is_list = false;
    Scalar count_type = Scalar::U8;  // lists only
    Scalar type = Scalar::F32;
};

struct Element {
    std::string name;
    uint64_t count = 0;
    std::vector<Property> props;
};

struct Header {
    Format format = Format::Ascii;
    std::vector<Element> elements;
    size_t body = 0;       // offset of the first byte after end_header
    size_t body_line = 0;  // its line number (ASCII messages)
};

std::vector<std::string> split(const char *p, const char *end)
{
    std::vector<std::string> out;
    while (p < end) {
        while (p < end && (*p == ' ' || *p == '\t' || *p == '\r'))
            ++p;
        const char *b = p;
        while (p < end && *p != ' ' && *p != '\t' && *p != '\r')
            ++p;
        if (p > b)
            out.emplace_back(b, p);
    }
    return out;
}

bool parse_u64(const std::string &s, uint64_t &v)
{
    if (s.empty() || s.size() > 19)
        return false;
    v = 0;
    for (char c : s) {
        if (c < '0' || c > '9')
            return false;
        v = v * 10 + uint64_t(c - '0');
    }
    return true;
}

Header parse_header(const std::string &path, const std::string &data)
{
    Header h;
    size_t pos = 0, line_no = 0;
    bool have_format = false;
    for (;;) {
        const size_t nl = data.find('\n', pos);
        if (nl == std::string::npos)
            mesh_fail(path, line_no == 0 ? "not a PLY file (empty)"
                                         : "PLY header has no end_header line");
        ++line_no;
        const auto tok = split(data.data() + pos, data.data() + nl);
        pos = nl + 1;
        auto at = [&](const std::string &why) {
            mesh_fail(path, "line " + std::to_string(line_no) + ": " + why);
        };
        if (line_no == 1) {
            if (tok.size() != 1 || tok[0] != "ply")
                mesh_fail(path, "not a PLY file (the first line is not 'ply')");
            continue;
        }
        if (tok.empty() || tok[0] == "comment" || tok[0] == "obj_info")
            continue;
        if (tok[0] == "end_header") {
            if (!have_format)
                at("end_header before the format line");
            h.body = pos;
            h.body_line = line_no + 1;
            return h;
        }
        if (tok[0] == "format") {
            if (have_format)
                at("a second format line");
            if (tok.size() != 3 || tok[2] != "1.0")
                at("format line must be 'format ascii|binary_little_endian|"
                   "binary_big_endian 1.0'");
            if (tok[1] == "ascii")
                h.format = Format::Ascii;
            else if (tok[1] == "binary_little_endian")
                h.format = Format::BinaryLE;
            else if (tok[1] == "binary_big_endian")
                h.format = Format::BinaryBE;
            else
                at("unknown PLY format '" + tok[1] + "'");
            have_format = true;
        } else if (tok[0] == "element") {
            Element e;
            if (tok.size() != 3 || !parse_u64(tok[2], e.count))
                at("element line must be 'element NAME COUNT'");
            e.name = tok[1];
            for (const auto &other : h.elements)
                if (other.name == e.name)
                    at("a second element '" + e.name + "'");
            h.elements.push_back(e);
        } else if (tok[0] == "property") {
            if (h.elements.empty())
                at("property before any element");
            Property p;
            if (tok.size() == 5 && tok[1] == "list") {
                p.is_list = true;
                if (!scalar_named(tok[2], p.count_type) || !is_integer(p.count_type))
                    at("a list's count type must be an integer type, not '" + tok[2] + "'");
                if (!scalar_named(tok[3], p.type))
                    at("unknown property type '" + tok[3] + "'");
                p.name = tok[4];
            } else if (tok.size() == 3 && tok[1] != "list") {
                if (!scalar_named(tok[1], p.type))
                    at("unknown property type '" + tok[1] + "'");
                p.name = tok[2];
            } else {
                at("property line must be 'property TYPE NAME' or "
                   "'property list COUNTTYPE TYPE NAME'");
            }
            auto &props = h.elements.back().props;
            for (const auto &other : props)
                if (other.name == p.name)
                    at("a second property '" + p.name + "' in element '" +
                       h.elements.back().name + "'");
            props.push_back(p);
        } else {
            at("unknown PLY header keyword '" + tok[0] + "'");
        }
    }
}

// The body, one element item at a time, in either encoding.
class Body {
public:
    Body(const std::string &path, const std::string &data, const Header &h)
        : path_(path), data_(data), pos_(h.body), line_(h.body_line - 1),
          format_(h.format)
    {
    }

    size_t remaining() const { return data_.size() - pos_; }

    // Starts item `index` of element `e`: in ASCII, its line.
    void begin(const Element &e, uint64_t index)
    {
        elem_ = &e;
        index_ = index;
        if (format_ != Format::Ascii)
            return;
        tokens_.clear();
        next_ = 0;
        while (tokens_.empty()) {
            if (pos_ >= data_.size())
                fail("the file ends before it");
            size_t nl = data_.find('\n', pos_);
            if (nl == std::string::npos)
                nl = data_.size();
            ++line_;
            tokens_ = split(data_.data() + pos_, data_.data() + nl);
            pos_ = nl < data_.size() ? nl + 1 : nl;
        }
    }

    // Ends the item: in ASCII, its line must hold nothing more.
    void end()
    {
        if (format_ == Format::Ascii && next_ != tokens_.size())
            fail(std::to_string(tokens_.size() - next_) + " values more than its properties");
    }

    int64_t read_int(Scalar t)
    {
        if (format_ == Format::Ascii) {
            const std::string &s = token();
            int64_t lo, hi;
            integer_range(t, lo, hi);
            char *end = nullptr;
            errno = 0;
            const long long v = std::strtoll(s.c_str(), &end, 10);
            if (end == s.c_str() || *end || errno == ERANGE)
                fail("'" + s + "' is not an integer");
            if (v < lo || v > hi)
                fail(s + " is out of its type's range");
            return v;
        }
        const uint64_t bits = take(scalar_size(t));
        switch (t) {
        case Scalar::I8: return int8_t(uint8_t(bits));
        case Scalar::U8: return uint8_t(bits);
        case Scalar::I16: return int16_t(uint16_t(bits));
        case Scalar::U16: return uint16_t(bits);
        case Scalar::I32: return int32_t(uint32_t(bits));
        default: return uint32_t(bits);
        }
    }

    // A value of any type as the float the card stores (doubles round).
    float read_float(Scalar t)
    {
        if (is_integer(t))
            return float(read_int(t));
        if (format_ == Format::Ascii) {
            const std::string &s = token();
            char *end = nullptr;
            // strtof for float: one correct rounding, not two through double
            const float v = t == Scalar::F32 ? std::strtof(s.c_str(), &end)
                                             : to_float(std::strtod(s.c_str(), &end));
            if (end == s.c_str() || *end)
                fail("'" + s + "' is not a number");
            return v;
        }
        if (t == Scalar::F32) {
            const uint32_t bits = uint32_t(take(4));
            float f;
            std::memcpy(&f, &bits, 4);
            return f;
        }
        const uint64_t bits = take(8);
        double d;
        std::memcpy(&d, &bits, 8);
        return to_float(d);
    }

    // A list's length, checked against what the file still holds.
    uint64_t read_count(const Property &p)
    {
        const int64_t n = read_int(p.count_type);
        if (n < 0)
            fail("list '" + p.name + "' has a negative length");
        const uint64_t left = format_ == Format::Ascii ? tokens_.size() - next_
                                                       : remaining() / scalar_size(p.type);
        if (uint64_t(n) > left)
            fail("list '" + p.name + "' announces " + std::to_string(n) +
                 " values, the " + (format_ == Format::Ascii ? "line" : "file") +
                 " holds fewer");
        return uint64_t(n);
    }

    void skip(const Property &p)
    {
        const uint64_t n = p.is_list ? read_count(p) : 1;
        for (uint64_t k = 0; k < n; ++k) {
            if (format_ == Format::Ascii)
                (void)read_float(p.type);  // checks that it is a number
            else
                pos_ += scalar_size(p.type);  // read_count checked the bytes
        }
    }

    [[noreturn]] void fail(const std::string &why) const
    {
        std::string where = elem_ ? "element " + elem_->name + " " + std::to_string(index_)
                                  : std::string("body");
        if (format_ == Format::Ascii)
            where = "line " + std::to_string(line_) + " (" + where + ")";
        mesh_fail(path_, where + ": " + why);
    }

private:
    const std::string &token()
    {
        if (next_ >= tokens_.size())
            fail("fewer values than its properties");
        return tokens_[next_++];
    }

    uint64_t take(size_t n)
    {
        if (remaining() < n)
            fail("the file ends inside it");
        const auto *b = reinterpret_cast<const unsigned char *>(data_.data() + pos_);
        pos_ += n;
        uint64_t v = 0;
        for (size_t k = 0; k < n; ++k) {
            const unsigned char byte = format_ == Format::BinaryLE ? b[k] : b[n - 1 - k];
            v |= uint64_t(byte) << (8 * k);
        }
        return v;
    }

    const std::string &path_;
    const std::string &data_;
    size_t pos_;
    size_t line_;
    Format format_;
    const Element *elem_ = nullptr;
    uint64_t index_ = 0;
    std::vector<std::string> tokens_;
    size_t next_ = 0;
};

int find_property(const Element &e, const char *name, bool list)
{
    for (size_t k = 0; k < e.props.size(); ++k)
        if (e.props[k].name == name && e.props[k].is_list == list)
            return int(k);
    return -1;
}

// The fewest bytes one item of `e` can take, so a count can be checked
// against the file before it is looped over.
uint64_t min_item_bytes(const Element &e, Format f)
{
    uint64_t n = 0;
    for (const auto &p : e.props)
        n += f == Format::Ascii ? 2 : scalar_size(p.is_list ? p.count_type : p.type);
    return n;
}

}  // namespace

Mesh load_ply(const std::string &path)
{
    const std::string data = read_mesh_file(path);
    const Header h = parse_header(path, data);

    const Element *vertex = nullptr, *face = nullptr;
    int xyz[3] = {-1, -1, -1}, list = -1;
    for (const auto &e : h.elements) {
        if (e.name == "vertex") {
            vertex = &e;
            static const char *const names[3] = {"x", "y", "z"};
            for (int k = 0; k < 3; ++k)
                if ((xyz[k] = find_property(e, names[k], false)) < 0)
                    mesh_fail(path, std::string("the vertex element has no scalar property ") +
                                        names[k]);
        } else if (e.name == "face") {
            face = &e;
            list = find_property(e, "vertex_indices", true);
            if (list < 0)
                list = find_property(e, "vertex_index", true);
            if (list < 0)
                mesh_fail(path, "the face element has no vertex_indices list");
            if (!is_integer(e.props[size_t(list)].type))
                mesh_fail(path, "the face element's vertex indices are not integers");
        }
    }
    if (!vertex)
        mesh_fail(path, "no vertex element");
    if (vertex->count > UINT32_MAX)
        mesh_fail(path, "more vertices than 32-bit indices can name");

    Mesh m;
    m.parts.push_back("");
    std::vector<uint32_t> poly;
    uint32_t face_no = 0;
    Body body(path, data, h);
    for (const auto &e : h.elements) {
        const uint64_t min = min_item_bytes(e, h.format);
        if (e.count > 0 && min == 0)
            mesh_fail(path, "element '" + e.name + "' has items but no properties");
        if (e.count > 0 && e.count > body.remaining() / min)
            mesh_fail(path, "element '" + e.name + "' announces " + std::to_string(e.count) +
                                " items, the file is too short for them");
        for (uint64_t i = 0; i < e.count; ++i) {
            body.begin(e, i);
            for (size_t k = 0; k < e.props.size(); ++k) {
                const Property &p = e.props[k];
                if (&e == vertex && (int(k) == xyz[0] || int(k) == xyz[1] || int(k) == xyz[2])) {
                    const float v = body.read_float(p.type);
                    if (!std::isfinite(v))
                        body.fail("coordinate " + p.name + " is not a finite float");
                    m.positions.push_back(v);
                    continue;
                }
                if (&e != face || int(k) != list) {
                    body.skip(p);
                    continue;
                }
                const uint64_t n = body.read_count(p);
                if (n < 3)
                    body.fail("a face of " + std::to_string(n) +
                              " vertices: lines and points are not surfaces");
                poly.clear();
                for (uint64_t c = 0; c < n; ++c) {
                    const int64_t vi = body.read_int(p.type);
                    if (vi < 0 || uint64_t(vi) >= vertex->count)
                        body.fail("vertex index " + std::to_string(vi) + " names no vertex (" +
                                  std::to_string(vertex->count) + " in the file)");
                    poly.push_back(uint32_t(vi));
                }
                add_fan(m, poly.data(), poly.size(), 0, face_no++);
            }
            body.end();
        }
    }
    // x, y, z may be declared in any order: put each vertex's back in place
    if (!(xyz[0] < xyz[1] && xyz[1] < xyz[2])) {
        int order[3] = {0, 1, 2};  // order[j]: which coordinate came j-th
        for (int a = 0; a < 3; ++a)
            for (int b = a + 1; b < 3; ++b)
                if (xyz[order[b]] < xyz[order[a]])
                    std::swap(order[a], order[b]);
        for (size_t v = 0; v < m.positions.size(); v += 3) {
            float got[3] = {m.positions[v], m.positions[v + 1], m.positions[v + 2]};
            for (int j = 0; j < 3; ++j)
                m.positions[v + size_t(order[j])] = got[j];
        }
    }
    return m;
}

}  // namespace detail
}  // namespace fpgray
