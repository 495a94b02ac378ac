#include "granular/trajectory_writer.hpp"

#include "granular/finite_output.hpp"

#include <cmath>
#include <cstdio>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>

namespace granular {
namespace fs = std::filesystem;
namespace {

constexpr char kXyz[] = "trajectory.xyz";
constexpr char kContactsCsv[] = "contacts.csv";
constexpr char kGrainsPvd[] = "grains.pvd";
constexpr char kContactsPvd[] = "contacts.pvd";
constexpr char kFrames[] = "frames";

// Appends printf-formatted text to a buffer (one frame is built in memory,
// written and dropped).
template <class... Args>
void put(std::string& buf, const char* format, Args... args) {
    char line[512];
    const int n = std::snprintf(line, sizeof line, format, args...);
    buf.append(line, static_cast<std::size_t>(std::max(n, 0)));
}

void cut_to(const fs::path& p, uint64_t bytes) {
    if (!fs::exists(p) || fs::file_size(p) < bytes)
        throw std::runtime_error("--resume: " + p.string() + " is shorter than the checkpoint says");
    fs::resize_file(p, bytes);
}

uint64_t flushed_size(std::ofstream& out, const fs::path& p) {
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + p.string());
    return fs::file_size(p);
}

}  // namespace

TrajectoryWriter::TrajectoryWriter(const fs::path& dir, const Config& config)
    : dir_(dir), snapshot_strain_(config.output.snapshot_strain),
      transient_(config.transient_strain()), contacts_(config.output.contacts) {
    state_.next_frame_strain =
        snapshot_strain_ > 0.0 ? transient_ : std::numeric_limits<double>::infinity();
}

void TrajectoryWriter::create() {
    fs::create_directories(dir_ / kFrames);
    { std::ofstream(dir_ / kXyz, std::ios::binary | std::ios::trunc); }
    grains_pvd_.create((dir_ / kGrainsPvd).string());
    state_.grains_pvd_end = grains_pvd_.body_end();
    if (contacts_) {
        {
            std::ofstream csv(dir_ / kContactsCsv, std::ios::binary | std::ios::trunc);
            csv << "frame,i,j,kx,ky,kz,fn,ft,fx,fy,fz,px,py,pz\n";
        }
        state_.contacts_bytes = fs::file_size(dir_ / kContactsCsv);
        contacts_pvd_.create((dir_ / kContactsPvd).string());
        state_.contacts_pvd_end = contacts_pvd_.body_end();
    }
    open_streams();
}

void TrajectoryWriter::open_streams() {
    xyz_.open(dir_ / kXyz, std::ios::binary | std::ios::app);
    if (!xyz_) throw std::runtime_error("cannot write " + (dir_ / kXyz).string());
    if (contacts_) {
        contacts_csv_.open(dir_ / kContactsCsv, std::ios::binary | std::ios::app);
        if (!contacts_csv_) throw std::runtime_error("cannot write " + (dir_ / kContactsCsv).string());
    }
}

void TrajectoryWriter::save(std::ostream& out) const {
    out.write(reinterpret_cast<const char*>(&state_), sizeof state_);
}

void TrajectoryWriter::load(std::istream& in) {
    in.read(reinterpret_cast<char*>(&state_), sizeof state_);
    if (!in) throw std::runtime_error("checkpoint is truncated (no frame writer state)");
    // Whatever was written after the checkpoint is written again.
    cut_to(dir_ / kXyz, state_.xyz_bytes);
    grains_pvd_.reopen((dir_ / kGrainsPvd).string(), state_.grains_pvd_end);
    if (contacts_) {
        cut_to(dir_ / kContactsCsv, state_.contacts_bytes);
        contacts_pvd_.reopen((dir_ / kContactsPvd).string(), state_.contacts_pvd_end);
    }
    for (const auto& entry : fs::directory_iterator(dir_ / kFrames)) {
        const std::string name = entry.path().filename().string();
        long long index = -1;
        char kind[16];
        if (std::sscanf(name.c_str(), "%15[a-z]_%lld.vtp", kind, &index) == 2 &&
            index >= state_.frames)
            fs::remove(entry.path());
    }
    open_streams();
}

void TrajectoryWriter::after_sample(const Simulation& sim) {
    if (sim.phase() == Simulation::Phase::Preparation) return;
    if (sim.strain() + 1e-12 < state_.next_frame_strain) return;
    write_frame(sim);
    const double k = std::floor((sim.strain() - transient_) / snapshot_strain_ + 1e-9) + 1.0;
    state_.next_frame_strain = transient_ + k * snapshot_strain_;
}

void TrajectoryWriter::finish(const Simulation& sim) {
    if (state_.last_frame_step != sim.steps()) write_frame(sim);
    xyz_.close();
    if (contacts_) contacts_csv_.close();
}

std::string TrajectoryWriter::frame_file(const char* kind) const {
    char name[64];
    std::snprintf(name, sizeof name, "%s/%s_%06lld.vtp", kFrames, kind,
                  static_cast<long long>(state_.frames));
    return name;
}

// Frames are streamed, not rendered whole like the result files, so their
// numbers are checked at the source before any of the frame is written.
static void require_finite_frame(const Simulation& sim, long long frame) {
    const Grains& g = sim.grains();
    auto finite = [](const Vec3& v) { return v.allFinite(); };
    for (std::size_t i = 0; i < g.size(); ++i)
        if (!finite(g.position[i]) || !finite(g.velocity[i]) || !finite(g.spin[i]))
            throw NonFiniteOutput("frame " + std::to_string(frame) + ": grain " +
                                  std::to_string(i) + " has a non-finite position, velocity "
                                  "or spin; nothing of this frame was written");
    for (const ContactRow& c : sim.solver().rows())
        if (!finite(c.impulse))
            throw NonFiniteOutput("frame " + std::to_string(frame) + ": contact " +
                                  std::to_string(c.i) + "-" + std::to_string(c.j) +
                                  " has a non-finite force; nothing of this frame was written");
    const ShearedCell& cell = sim.cell();
    if (!std::isfinite(cell.Ly) || !std::isfinite(cell.shear_offset))
        throw NonFiniteOutput("frame " + std::to_string(frame) + ": the cell is not finite");
}

void TrajectoryWriter::write_frame(const Simulation& sim) {
    require_finite_frame(sim, static_cast<long long>(state_.frames));
    write_xyz(sim);
    const std::string grains_vtp = frame_file("grains");
    write_grains_vtp(sim, grains_vtp);
    grains_pvd_.add(sim.time(), grains_vtp);
    state_.grains_pvd_end = grains_pvd_.body_end();
    if (contacts_) {
        const std::string contacts_vtp = frame_file("contacts");
        write_contacts(sim, contacts_vtp);
        contacts_pvd_.add(sim.time(), contacts_vtp);
        state_.contacts_pvd_end = contacts_pvd_.body_end();
    }
    state_.last_frame_step = sim.steps();
    ++state_.frames;
}

// Extended XYZ: the Lees–Edwards offset is the tilt of the y cell vector, so
// the periodic images of the sheared cell are the lattice translates.
// Velocities are lab-frame (the affine dilation of y included). They are
// written twice: as `velo` (the name OVITO reads) and as `momenta` with the
// grain's `masses` (the simulator's own m = rho 4/3 pi r^3), since ASE takes
// velocities only as momenta / masses. The new columns come last, so a reader
// by column position sees the columns of earlier versions unchanged.
void TrajectoryWriter::write_xyz(const Simulation& sim) {
    const Grains& g = sim.grains();
    const ShearedCell& c = sim.cell();
    std::string buf;
    buf.reserve(g.size() * 220 + 512);
    put(buf, "%zu\n", g.size());
    put(buf,
        "Lattice=\"%.10g 0 0 %.10g %.10g 0 0 0 %.10g\" "
        "Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3:masses:R:1:momenta:R:3 "
        "Time=%.12g Strain=%.12g Offset=%.12g Step=%lld Frame=%lld pbc=\"T T T\"\n",
        c.Lx, c.shear_offset, c.Ly, c.Lz, sim.time(), sim.strain(), c.shear_offset,
        static_cast<long long>(sim.steps()), static_cast<long long>(state_.frames));
    const double dilation = c.dilation_rate();
    for (std::size_t i = 0; i < g.size(); ++i) {
        const Vec3& x = g.position[i];
        const Vec3 v(g.velocity[i].x(), g.velocity[i].y() + dilation * x.y(), g.velocity[i].z());
        const Vec3& w = g.spin[i];
        const double m = g.mass(i);
        put(buf,
            "X %.10g %.10g %.10g %.10g %.8g %.8g %.8g %.8g %.8g %.8g %.12g %.12g %.12g %.12g\n",
            x.x(), x.y(), x.z(), g.radius[i], v.x(), v.y(), v.z(), w.x(), w.y(), w.z(), m,
            m * v.x(), m * v.y(), m * v.z());
    }
    xyz_ << buf;
    state_.xyz_bytes = flushed_size(xyz_, dir_ / kXyz);
}

void TrajectoryWriter::write_grains_vtp(const Simulation& sim, const std::string& vtp_name) {
    const Grains& g = sim.grains();
    const double dilation = sim.cell().dilation_rate();
    VtkPolyData d;
    VtkArray radius{"radius", 1, {}}, velocity{"velocity", 3, {}}, omega{"omega", 3, {}};
    for (std::size_t i = 0; i < g.size(); ++i) {
        const Vec3& x = g.position[i];
        const Vec3 v(g.velocity[i].x(), g.velocity[i].y() + dilation * x.y(), g.velocity[i].z());
        for (int k = 0; k < 3; ++k) {
            d.points.push_back(static_cast<float>(x[k]));
            velocity.values.push_back(static_cast<float>(v[k]));
            omega.values.push_back(static_cast<float>(g.spin[i][k]));
        }
        radius.values.push_back(static_cast<float>(g.radius[i]));
    }
    d.point_data = {std::move(radius), std::move(velocity), std::move(omega)};
    write_vtp((dir_ / vtp_name).string(), d);
}

// Force-carrying contacts of the last step: force = impulse / dt on i (minus
// on j); fn = f.n >= 0 with n the unit normal from j's image to i;
// ft = |f - fn n|. The image is the one nearest to i in this frame's
// positions, so that b = x_i - (x_j + kx a1 + ky a2 + kz a3) with the
// frame's Lattice vectors.
void TrajectoryWriter::write_contacts(const Simulation& sim, const std::string& vtp_name) {
    const Grains& g = sim.grains();
    const ShearedCell& cell = sim.cell();
    const double inv_dt = 1.0 / sim.dt();
    std::string buf;
    VtkPolyData d;
    d.lines = true;
    VtkArray fn_a{"fn", 1, {}}, ft_a{"ft", 1, {}}, force_a{"force", 3, {}};
    for (const ContactRow& c : sim.solver().rows()) {
        if (c.impulse.isZero(0.0)) continue;
        const Vec3& xi = g.position[c.i];
        const ImageShift k = cell.nearest_image(xi, g.position[c.j]);
        const Vec3 b = cell.branch(xi, g.position[c.j], k);
        const Vec3 f = c.impulse * inv_dt;
        const double fn = f.dot(c.normal);
        const double ft = (f - fn * c.normal).norm();
        const double len = b.norm();
        const double ri = g.radius[c.i], rj = g.radius[c.j];
        const Vec3 p = xi - b * ((ri + 0.5 * (len - ri - rj)) / len);
        put(buf, "%lld,%d,%d,%d,%d,%d,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g\n",
            static_cast<long long>(state_.frames), c.i, c.j, k.kx, k.ky, k.kz, fn, ft, f.x(),
            f.y(), f.z(), p.x(), p.y(), p.z());
        const Vec3 xj_image = xi - b;
        for (int q = 0; q < 3; ++q) d.points.push_back(static_cast<float>(xi[q]));
        for (int q = 0; q < 3; ++q) d.points.push_back(static_cast<float>(xj_image[q]));
        fn_a.values.push_back(static_cast<float>(fn));
        ft_a.values.push_back(static_cast<float>(ft));
        for (int q = 0; q < 3; ++q) force_a.values.push_back(static_cast<float>(f[q]));
    }
    contacts_csv_ << buf;
    state_.contacts_bytes = flushed_size(contacts_csv_, dir_ / kContactsCsv);
    d.cell_data = {std::move(fn_a), std::move(ft_a), std::move(force_a)};
    write_vtp((dir_ / vtp_name).string(), d);
}

}  // namespace granular
