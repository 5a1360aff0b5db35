#pragma once
// Reads back what a test needs of a PDF that Cairo wrote: the header, the
// page objects with their MediaBox, and the content streams inflated
// (Cairo compresses them with FlateDecode), so that a test can look for the
// drawing operators themselves.

#include <zlib.h>

#include <array>
#include <cstddef>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace smarticles::test {

struct PdfSummary {
    bool header = false;                    ///< starts with "%PDF-"
    bool trailer = false;                   ///< ends with "%%EOF" (and a line end)
    std::vector<std::array<double, 4>> media_boxes;  ///< one per /Type /Page object
    std::vector<std::string> contents;      ///< every stream, inflated when it is FlateDecode
};

/// The bytes of a zlib stream inflated, or nullopt when they are not one.
inline std::optional<std::string> inflate_bytes(const std::string& in) {
    z_stream z{};
    if (inflateInit(&z) != Z_OK) return std::nullopt;
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
    z.avail_in = static_cast<uInt>(in.size());
    std::string out;
    char buf[16384];
    int rc = Z_OK;
    while (rc == Z_OK) {
        z.next_out = reinterpret_cast<Bytef*>(buf);
        z.avail_out = sizeof buf;
        rc = inflate(&z, Z_NO_FLUSH);
        out.append(buf, sizeof buf - z.avail_out);
    }
    inflateEnd(&z);
    if (rc != Z_STREAM_END) return std::nullopt;
    return out;
}

inline PdfSummary read_pdf(const std::string& pdf) {
    PdfSummary s;
    s.header = pdf.rfind("%PDF-", 0) == 0;
    const std::size_t eof = pdf.rfind("%%EOF");
    s.trailer = eof != std::string::npos && pdf.find_first_not_of("\r\n", eof + 5) == std::string::npos;
    // Objects: "N 0 obj ... endobj"; a page is one whose dictionary says
    // /Type /Page (not /Pages).
    for (std::size_t at = pdf.find(" obj"); at != std::string::npos; at = pdf.find(" obj", at + 4)) {
        const std::size_t end = pdf.find("endobj", at);
        if (end == std::string::npos) break;
        const std::string obj = pdf.substr(at, end - at);
        const std::size_t stream = obj.find("stream\n");
        const std::string dict = obj.substr(0, stream);
        if (const std::size_t t = dict.find("/Type /Page"); t != std::string::npos && dict.compare(t, 12, "/Type /Pages") != 0) {
            std::array<double, 4> box{-1, -1, -1, -1};
            if (const std::size_t m = dict.find("/MediaBox ["); m != std::string::npos) {
                std::istringstream nums(dict.substr(m + 11));
                nums >> box[0] >> box[1] >> box[2] >> box[3];
            }
            s.media_boxes.push_back(box);
        }
        if (stream != std::string::npos) {
            const std::size_t begin = stream + 7;
            const std::size_t stop = obj.rfind("endstream");
            if (stop == std::string::npos || stop < begin) continue;
            std::string data = obj.substr(begin, stop - begin);
            while (!data.empty() && (data.back() == '\n' || data.back() == '\r')) data.pop_back();
            if (dict.find("/FlateDecode") != std::string::npos) {
                if (auto inflated = inflate_bytes(data)) s.contents.push_back(std::move(*inflated));
            } else {
                s.contents.push_back(std::move(data));
            }
        }
        at = end;
    }
    return s;
}

/// Counts of the path operators in a content stream: moveto (m), lineto
/// (l) and stroke (S), as whole tokens.
struct PathOps {
    std::size_t moves = 0, lines = 0, strokes = 0;
};

inline PathOps path_ops(const std::string& content) {
    PathOps ops;
    std::istringstream in(content);
    for (std::string tok; in >> tok;) {
        ops.moves += tok == "m";
        ops.lines += tok == "l";
        ops.strokes += tok == "S";
    }
    return ops;
}

}  // namespace smarticles::test
