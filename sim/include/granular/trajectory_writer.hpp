#pragma once
// Frames of a run for OVITO, ParaView and ASE (README: "Frames"), streamed:
// each frame is appended to the open files and nothing of it is kept.
//
//   trajectory.xyz           extended XYZ, one frame after another
//   grains.pvd               ParaView collection of frames/grains_NNNNNN.vtp
//   contacts.csv             (output.contacts) force-carrying contacts, all frames
//   contacts.pvd             (output.contacts) collection of frames/contacts_NNNNNN.vtp
//
// Frames are taken at sample ends: the first one at or after the end of the
// transient, then one every output.snapshot_strain; the final configuration
// is always a frame. The state (frames written, file lengths) goes into the
// checkpoint, so a resumed run truncates the files to the checkpoint and
// continues them without a duplicated or missing frame.
#include "granular/simulation.hpp"
#include "granular/vtk_files.hpp"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iosfwd>
#include <string>

namespace granular {

class TrajectoryWriter {
public:
    TrajectoryWriter(const std::filesystem::path& dir, const Config& config);

    void create();                 // a new run: files with their headers
    void save(std::ostream& out) const;
    void load(std::istream& in);   // a resumed run: state, files cut back to it

    // After a completed sample: writes a frame if one is due.
    void after_sample(const Simulation& sim);
    // End of the run: the final frame, unless the last step has one already.
    void finish(const Simulation& sim);

    long long frames() const { return state_.frames; }

private:
    struct State {
        int64_t frames = 0;
        double next_frame_strain = 0.0;
        int64_t last_frame_step = -1;
        uint64_t xyz_bytes = 0, contacts_bytes = 0;
        uint64_t grains_pvd_end = 0, contacts_pvd_end = 0;
    };
    void open_streams();
    void write_frame(const Simulation& sim);
    void write_xyz(const Simulation& sim);
    void write_contacts(const Simulation& sim, const std::string& vtp_name);
    void write_grains_vtp(const Simulation& sim, const std::string& vtp_name);
    std::string frame_file(const char* kind) const;

    std::filesystem::path dir_;
    double snapshot_strain_, transient_;
    bool contacts_;
    State state_;
    std::ofstream xyz_, contacts_csv_;
    PvdCollection grains_pvd_, contacts_pvd_;
};

}  // namespace granular
