#pragma once
// VTK XML files that ParaView opens: PolyData (.vtp) of points or line
// segments with named arrays (inline base64 binary, little endian), and the
// streamed .pvd collection that lists the frames in time.
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace granular {

// One named array of `components` values per point or per cell.
struct VtkArray {
    std::string name;
    int components = 1;
    std::vector<float> values;  // Float32 (what ParaView draws with)
};

// Points (3 floats each) joined either as vertices (lines == false: one
// vertex per point) or as line segments (lines == true: points 2k, 2k+1).
struct VtkPolyData {
    std::vector<float> points;
    bool lines = false;
    std::vector<VtkArray> point_data;
    std::vector<VtkArray> cell_data;
};

void write_vtp(const std::string& path, const VtkPolyData& data);

// A .pvd collection kept valid after every frame: each frame appends one
// DataSet line and rewrites the closing tags. body_end() is the byte offset
// after the last DataSet line; a resumed run truncates the file to it.
class PvdCollection {
public:
    void create(const std::string& path);
    void reopen(const std::string& path, uint64_t body_end);
    void add(double time, const std::string& file);
    uint64_t body_end() const { return body_end_; }
    bool is_open() const { return out_.is_open(); }

private:
    void write_footer();
    std::fstream out_;
    uint64_t body_end_ = 0;
};

}  // namespace granular
