// SPDX-License-Identifier: MIT
// A small reader for the geometry of pbrt-v3 scene files (pbrt_scene.hpp).
// Matrices as pbrt-v3's api.cpp keeps them: the file lists a matrix
// column by column (pbrt transposes what it reads), a transformation
// directive multiplies the current matrix on the right.
#include "pbrt_scene.hpp"

#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace fpgex {

namespace {

using Mat = std::array<double, 16>;  // row-major

Mat identity()
{
    Mat m{};
    m[0] = m[5] = m[10] = m[15] = 1;
    return m;
}

Mat mul(const Mat &a, const Mat &b)
{
    Mat c{};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k)
                c[4 * i + j] += a[4 * i + k] * b[4 * k + j];
    return c;
}

struct Token {
    enum Kind { Name, String, Number, Open, Close } kind;
    std::string text;
    double value = 0;
};

std::vector<Token> tokenize(const std::string &path)
{
    std::ifstream f(path);
    if (!f)
        throw std::runtime_error(path + ": cannot open");
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string s = ss.str();
    std::vector<Token> out;
    for (size_t i = 0; i < s.size();) {
        const char c = s[i];
        if (std::isspace((unsigned char)c)) {
            ++i;
        } else if (c == '#') {
            while (i < s.size() && s[i] != '\n')
                ++i;
        } else if (c == '[' || c == ']') {
            out.push_back({c == '[' ? Token::Open : Token::Close, std::string(1, c)});
            ++i;
        } else if (c == '"') {
            const size_t end = s.find('"', i + 1);
            if (end == std::string::npos)
                throw std::runtime_error(path + ": unterminated string");
            out.push_back({Token::String, s.substr(i + 1, end - i - 1)});
            i = end + 1;
        } else {
            size_t j = i;
            while (j < s.size() && !std::isspace((unsigned char)s[j]) && s[j] != '[' &&
                   s[j] != ']' && s[j] != '"' && s[j] != '#')
                ++j;
            Token t{Token::Name, s.substr(i, j - i)};
            char *end = nullptr;
            t.value = std::strtod(t.text.c_str(), &end);
            if (end && *end == 0)
                t.kind = Token::Number;
            out.push_back(t);
            i = j;
        }
    }
    return out;
}

std::string dir_of(const std::string &path)
{
    const size_t slash = path.rfind('/');
    return slash == std::string::npos ? "." : path.substr(0, slash);
}

struct Reader {
    PbrtScene scene;
    Mat ctm = identity();
    std::vector<Mat> stack;

    // arguments of a directive: tokens up to the next directive name
    static std::vector<Token> args(const std::vector<Token> &t, size_t &i)
    {
        std::vector<Token> a;
        while (i < t.size() && t[i].kind != Token::Name)
            a.push_back(t[i++]);
        return a;
    }
    static std::vector<double> numbers(const std::vector<Token> &a)
    {
        std::vector<double> v;
        for (const Token &t : a)
            if (t.kind == Token::Number)
                v.push_back(t.value);
        return v;
    }

    void add_mesh(const std::vector<float> &p, const std::vector<uint32_t> &idx)
    {
        const uint32_t base = uint32_t(scene.mesh.vertex_count());
        for (size_t v = 0; v + 2 < p.size(); v += 3) {
            double w[3];
            for (int r = 0; r < 3; ++r)
                w[r] = ctm[4 * r] * p[v] + ctm[4 * r + 1] * p[v + 1] + ctm[4 * r + 2] * p[v + 2] +
                       ctm[4 * r + 3];
            for (int r = 0; r < 3; ++r)
                scene.mesh.positions.push_back(float(w[r]));
        }
        for (uint32_t i : idx)
            scene.mesh.indices.push_back(base + i);
        scene.shapes++;
    }

    void shape(const std::string &file, const std::vector<Token> &a)
    {
        if (a.empty() || a[0].kind != Token::String)
            throw std::runtime_error(file + ": Shape without a type");
        const std::string type = a[0].text;
        // "type name" value pairs
        std::string filename;
        std::vector<double> P, indices;
        for (size_t k = 1; k < a.size(); ++k) {
            if (a[k].kind != Token::String)
                continue;
            const std::string decl = a[k].text;
            std::vector<Token> val;
            if (k + 1 < a.size() && a[k + 1].kind == Token::Open) {
                size_t m = k + 2;
                while (m < a.size() && a[m].kind != Token::Close)
                    val.push_back(a[m++]);
                k = m;
            } else if (k + 1 < a.size()) {
                val.push_back(a[++k]);
            }
            if (decl == "string filename" && !val.empty())
                filename = val[0].text;
            else if (decl == "point P" || decl == "point3 P")
                P = numbers(val);
            else if (decl == "integer indices")
                indices = numbers(val);
        }
        if (type == "plymesh") {
            const std::string ply = dir_of(file) + "/" + filename;
            const fpgray::Mesh m = fpgray::load_mesh(ply);
            add_mesh(m.positions, m.indices);
        } else if (type == "trianglemesh") {
            std::vector<float> p(P.begin(), P.end());
            std::vector<uint32_t> idx;
            for (double d : indices)
                idx.push_back(uint32_t(d));
            add_mesh(p, idx);
        }
        // other shapes (spheres, curves) are not triangles: the card has
        // none of them (thesis 4.2, Restrictions)
    }

    void read(const std::string &file, const std::string &root_dir)
    {
        const std::vector<Token> t = tokenize(file);
        for (size_t i = 0; i < t.size();) {
            if (t[i].kind != Token::Name) {
                ++i;
                continue;
            }
            const std::string d = t[i++].text;
            const std::vector<Token> a = args(t, i);
            const std::vector<double> v = numbers(a);
            if (d == "AttributeBegin" || d == "TransformBegin") {
                stack.push_back(ctm);
            } else if (d == "AttributeEnd" || d == "TransformEnd") {
                if (stack.empty())
                    throw std::runtime_error(file + ": unbalanced " + d);
                ctm = stack.back();
                stack.pop_back();
            } else if (d == "WorldBegin" || d == "Identity") {
                ctm = identity();
            } else if (d == "Transform" || d == "ConcatTransform") {
                if (v.size() != 16)
                    throw std::runtime_error(file + ": " + d + " needs 16 numbers");
                Mat m{};
                for (int r = 0; r < 4; ++r)
                    for (int c = 0; c < 4; ++c)
                        m[4 * r + c] = v[size_t(4 * c + r)];  // transposed
                ctm = d == "Transform" ? m : mul(ctm, m);
            } else if (d == "Translate" && v.size() == 3) {
                Mat m = identity();
                m[3] = v[0];
                m[7] = v[1];
                m[11] = v[2];
                ctm = mul(ctm, m);
            } else if (d == "Scale" && v.size() == 3) {
                Mat m = identity();
                m[0] = v[0];
                m[5] = v[1];
                m[10] = v[2];
                ctm = mul(ctm, m);
            } else if (d == "Rotate" && v.size() == 4) {
                double ax[3] = {v[1], v[2], v[3]};
                const double l = std::sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
                for (double &x : ax)
                    x /= l;
                const double th = v[0] * M_PI / 180, s = std::sin(th), c = std::cos(th);
                Mat m = identity();
                m[0] = ax[0] * ax[0] + (1 - ax[0] * ax[0]) * c;
                m[1] = ax[0] * ax[1] * (1 - c) - ax[2] * s;
                m[2] = ax[0] * ax[2] * (1 - c) + ax[1] * s;
                m[4] = ax[0] * ax[1] * (1 - c) + ax[2] * s;
                m[5] = ax[1] * ax[1] + (1 - ax[1] * ax[1]) * c;
                m[6] = ax[1] * ax[2] * (1 - c) - ax[0] * s;
                m[8] = ax[0] * ax[2] * (1 - c) - ax[1] * s;
                m[9] = ax[1] * ax[2] * (1 - c) + ax[0] * s;
                m[10] = ax[2] * ax[2] + (1 - ax[2] * ax[2]) * c;
                ctm = mul(ctm, m);
            } else if (d == "LookAt" && v.size() == 9) {
                for (int k = 0; k < 3; ++k) {
                    scene.eye[k] = float(v[size_t(k)]);
                    scene.look[k] = float(v[size_t(3 + k)]);
                    scene.up[k] = float(v[size_t(6 + k)]);
                }
            } else if (d == "Camera") {
                for (size_t k = 0; k + 1 < a.size(); ++k)
                    if (a[k].kind == Token::String && a[k].text == "float fov") {
                        const std::vector<double> f = numbers({a[k + 1], k + 2 < a.size() ? a[k + 2] : a[k + 1]});
                        if (!f.empty())
                            scene.fov = float(f[0]);
                    }
            } else if (d == "Include" && !a.empty() && a[0].kind == Token::String) {
                read(root_dir + "/" + a[0].text, root_dir);
            } else if (d == "Shape") {
                shape(root_dir + "/x", a);
            }
        }
    }
};

}  // namespace

PbrtScene load_pbrt_scene(const std::string &path)
{
    Reader r;
    r.read(path, dir_of(path));
    if (!r.scene.mesh.triangle_count())
        throw std::runtime_error(path + ": no triangle meshes");
    return std::move(r.scene);
}

}  // namespace fpgex
