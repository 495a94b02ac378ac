#include "granular/vtk_files.hpp"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace granular {
namespace {

std::string base64(const std::vector<unsigned char>& bytes) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    std::size_t k = 0;
    for (; k + 2 < bytes.size(); k += 3) {
        const uint32_t v = (bytes[k] << 16) | (bytes[k + 1] << 8) | bytes[k + 2];
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += table[(v >> 6) & 63];
        out += table[v & 63];
    }
    if (k < bytes.size()) {
        const bool two = k + 1 < bytes.size();
        const uint32_t v = (bytes[k] << 16) | (two ? bytes[k + 1] << 8 : 0);
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += two ? table[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

// Inline binary DataArray content: base64 of a UInt32 byte count followed by
// the raw little-endian values (VTK's uncompressed "binary" format).
template <class T>
std::string encoded(const std::vector<T>& values) {
    const uint32_t n = static_cast<uint32_t>(values.size() * sizeof(T));
    std::vector<unsigned char> bytes(sizeof n + n);
    std::memcpy(bytes.data(), &n, sizeof n);
    if (n) std::memcpy(bytes.data() + sizeof n, values.data(), n);
    return base64(bytes);
}

void write_array(std::ostream& o, const char* type, const std::string& name, int components,
                 const std::string& data) {
    o << "      <DataArray type=\"" << type << "\" Name=\"" << name
      << "\" NumberOfComponents=\"" << components << "\" format=\"binary\">\n        " << data
      << "\n      </DataArray>\n";
}

void write_arrays(std::ostream& o, const char* tag, const std::vector<VtkArray>& arrays) {
    if (arrays.empty()) return;
    o << "    <" << tag << " Scalars=\"" << arrays.front().name << "\">\n";
    for (const VtkArray& a : arrays) write_array(o, "Float32", a.name, a.components, encoded(a.values));
    o << "    </" << tag << ">\n";
}

}  // namespace

void write_vtp(const std::string& path, const VtkPolyData& d) {
    std::ofstream o(path, std::ios::binary);
    if (!o) throw std::runtime_error("cannot write " + path);
    const std::size_t n_points = d.points.size() / 3;
    const std::size_t n_cells = d.lines ? n_points / 2 : n_points;
    const int per_cell = d.lines ? 2 : 1;
    std::vector<int32_t> connectivity(n_cells * per_cell), offsets(n_cells);
    for (std::size_t k = 0; k < connectivity.size(); ++k) connectivity[k] = static_cast<int32_t>(k);
    for (std::size_t c = 0; c < n_cells; ++c) offsets[c] = static_cast<int32_t>((c + 1) * per_cell);
    const char* cell_tag = d.lines ? "Lines" : "Verts";
    o << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt32\">\n  <PolyData>\n"
      << "    <Piece NumberOfPoints=\"" << n_points << "\" NumberOfVerts=\""
      << (d.lines ? 0 : n_cells) << "\" NumberOfLines=\"" << (d.lines ? n_cells : 0)
      << "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
    write_arrays(o, "PointData", d.point_data);
    write_arrays(o, "CellData", d.cell_data);
    o << "    <Points>\n";
    write_array(o, "Float32", "Points", 3, encoded(d.points));
    o << "    </Points>\n    <" << cell_tag << ">\n";
    write_array(o, "Int32", "connectivity", 1, encoded(connectivity));
    write_array(o, "Int32", "offsets", 1, encoded(offsets));
    o << "    </" << cell_tag << ">\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    if (!o) throw std::runtime_error("cannot write " + path);
}

void PvdCollection::create(const std::string& path) {
    {
        std::ofstream head(path, std::ios::binary | std::ios::trunc);
        head << "<?xml version=\"1.0\"?>\n"
             << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             << "  <Collection>\n";
        if (!head) throw std::runtime_error("cannot write " + path);
    }
    reopen(path, std::filesystem::file_size(path));
}

void PvdCollection::reopen(const std::string& path, uint64_t body_end) {
    std::filesystem::resize_file(path, body_end);
    out_.open(path, std::ios::in | std::ios::out | std::ios::binary);
    if (!out_) throw std::runtime_error("cannot write " + path);
    body_end_ = body_end;
    write_footer();
}

void PvdCollection::add(double time, const std::string& file) {
    char line[64];
    std::snprintf(line, sizeof line, "%.12g", time);
    out_.seekp(static_cast<std::streamoff>(body_end_));
    out_ << "    <DataSet timestep=\"" << line << "\" part=\"0\" file=\"" << file << "\"/>\n";
    body_end_ = static_cast<uint64_t>(out_.tellp());
    write_footer();
}

void PvdCollection::write_footer() {
    out_.seekp(static_cast<std::streamoff>(body_end_));
    out_ << "  </Collection>\n</VTKFile>\n";
    out_.flush();
    if (!out_) throw std::runtime_error("cannot write a .pvd collection");
}

}  // namespace granular
