#include "granular/config.hpp"

#include "granular/config_bounds.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace granular {
namespace {

// The schema: every accepted key, per section. Anything else is rejected so a
// typo never silently falls back to a default.
const std::map<std::string, std::set<std::string>>& schema() {
    static const std::map<std::string, std::set<std::string>> keys = {
        {"grains", {"count", "radius_min", "radius_max", "density", "seed"}},
        {"contact", {"friction", "friction_upper", "interface"}},
        {"box", {"aspect"}},
        {"drive", {"pressure", "inertia", "shear_rate", "strain", "transient"}},
        {"numerics",
         {"dt", "dt_scale", "stopping_rule", "stress_tolerance", "penetration_tolerance",
          "tolerance", "tolerance_strain_step", "velocity_tolerance", "residual_check_interval",
          "max_sweeps", "acceleration", "skin", "barostat_mass", "overlap_correction",
          "preparation_time", "threads"}},
        {"output", {"layers", "sample_strain", "checkpoint_seconds", "snapshot_strain", "contacts"}},
    };
    return keys;
}

class Reader {
public:
    Reader(const toml::table& root, std::string origin)
        : root_(root), origin_(std::move(origin)) {}

    const toml::node* find(const std::string& section, const std::string& key) const {
        const toml::node* s = root_.get(section);
        if (!s || !s->is_table()) return nullptr;
        return s->as_table()->get(key);
    }

    std::optional<double> number(const std::string& section, const std::string& key) const {
        const toml::node* n = find(section, key);
        if (!n) return std::nullopt;
        if (auto f = n->value_exact<double>()) return check_finite(section, key, *f);
        if (auto i = n->value_exact<int64_t>()) return static_cast<double>(*i);
        fail(section + "." + key + " must be a number");
    }

    std::optional<long long> integer(const std::string& section, const std::string& key) const {
        const toml::node* n = find(section, key);
        if (!n) return std::nullopt;
        if (auto i = n->value_exact<int64_t>()) return static_cast<long long>(*i);
        if (auto f = n->value_exact<double>()) {
            if (std::floor(*f) == *f && std::abs(*f) < 9e15) return static_cast<long long>(*f);
        }
        fail(section + "." + key + " must be an integer");
    }

    std::optional<bool> boolean(const std::string& section, const std::string& key) const {
        const toml::node* n = find(section, key);
        if (!n) return std::nullopt;
        if (auto b = n->value_exact<bool>()) return *b;
        fail(section + "." + key + " must be true or false");
    }

    std::optional<std::string> text(const std::string& section, const std::string& key) const {
        const toml::node* n = find(section, key);
        if (!n) return std::nullopt;
        if (auto v = n->value_exact<std::string>()) return *v;
        fail(section + "." + key + " must be a string");
    }

    [[noreturn]] void fail(const std::string& what) const {
        throw ConfigError(origin_ + ": " + what);
    }

private:
    double check_finite(const std::string& section, const std::string& key, double v) const {
        if (!std::isfinite(v)) fail(section + "." + key + " must be finite");
        return v;
    }
    const toml::table& root_;
    std::string origin_;
};

void reject_unknown_keys(const toml::table& root, const Reader& reader) {
    for (const auto& [section_key, section] : root) {
        const std::string section_name(section_key.str());
        auto it = schema().find(section_name);
        if (it == schema().end()) reader.fail("unknown section [" + section_name + "]");
        if (!section.is_table()) reader.fail("[" + section_name + "] must be a table");
        for (const auto& [key, value] : *section.as_table()) {
            (void)value;
            const std::string name(key.str());
            if (!it->second.count(name))
                reader.fail("unknown key '" + section_name + "." + name + "'");
        }
    }
}

// "section.key=value": the value is TOML syntax, parsed by toml++ itself.
void apply_override(toml::table& root, const std::string& assignment) {
    const auto eq = assignment.find('=');
    const auto dot = assignment.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot > eq)
        throw ConfigError("--set " + assignment + ": expected section.key=value");
    const std::string section = assignment.substr(0, dot);
    const std::string key = assignment.substr(dot + 1, eq - dot - 1);
    const std::string value = assignment.substr(eq + 1);
    if (section.empty() || key.empty() || value.empty())
        throw ConfigError("--set " + assignment + ": expected section.key=value");
    toml::table parsed;
    try {
        parsed = toml::parse("v = " + value);
    } catch (const toml::parse_error& e) {
        throw ConfigError("--set " + assignment + ": value is not valid TOML (" +
                          std::string(e.description()) + ")");
    }
    toml::node* existing = root.get(section);
    if (!existing) {
        root.insert(section, toml::table{});
        existing = root.get(section);
    }
    if (!existing->is_table()) throw ConfigError("--set " + assignment + ": [" + section + "] is not a table");
    existing->as_table()->insert_or_assign(key, *parsed.get("v"));
}

void require(bool ok, const Reader& r, const std::string& what) {
    if (!ok) r.fail(what);
}

// A bound or a value in a message: shortest form ("1e+06", "0.25").
std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}
std::string num(long long v) { return std::to_string(v); }
std::string num(int v) { return std::to_string(v); }

void require_scale(double v, const Reader& r, const std::string& name) {
    require(v >= bounds::kMinScale && v <= bounds::kMaxScale, r,
            name + " must be in [" + num(bounds::kMinScale) + ", " + num(bounds::kMaxScale) +
                "] (products of such scales overflow or lose all precision)");
}

}  // namespace

double Config::time_unit() const {
    return mean_diameter() * std::sqrt(grains.density / drive.pressure);
}

double Config::shear_rate() const {
    if (drive.shear_rate) return *drive.shear_rate;
    return *drive.inertia / time_unit();
}

double Config::inertia() const { return shear_rate() * time_unit(); }

double Config::time_step() const {
    if (numerics.dt) return *numerics.dt;
    // Resolve rearrangements (time scale t0) and keep the strain per step small.
    const double dt = numerics.dt_scale * time_unit();
    return std::min(dt, bounds::kAutoStrainPerStep / shear_rate());
}

double Config::shear_tolerance() const {
    const double reference = numerics.tolerance_strain_step;
    if (reference <= 0.0) return numerics.tolerance;
    return numerics.tolerance * std::min(1.0, shear_rate() * time_step() / reference);
}

Config::StepEstimate Config::estimated_steps() const {
    const double dt = time_step();
    StepEstimate e;
    e.preparation = std::ceil(numerics.preparation_time * time_unit() / dt);
    e.shear = std::ceil(drive.strain / (shear_rate() * dt));
    return e;
}

double Config::transient_strain() const {
    return drive.transient ? *drive.transient : 0.25 * drive.strain;
}

Config parse_config(const std::string& toml_text, const std::string& origin,
                    const std::vector<std::string>& overrides) {
    toml::table root;
    try {
        root = toml::parse(toml_text, origin);
    } catch (const toml::parse_error& e) {
        const auto& where = e.source().begin;
        throw ConfigError(origin + ":" + std::to_string(where.line) + ": malformed TOML: " +
                          std::string(e.description()));
    }
    for (const auto& o : overrides) apply_override(root, o);

    const Reader r(root, origin);
    reject_unknown_keys(root, r);

    namespace b = bounds;
    Config c;
    auto count = r.integer("grains", "count");
    require(count.has_value(), r, "grains.count is required");
    require(*count >= b::kMinGrains && *count <= b::kMaxGrains, r,
            "grains.count must be in [" + num(b::kMinGrains) + ", " + num(b::kMaxGrains) + "]");
    c.grains.count = static_cast<int>(*count);

    auto rmin = r.number("grains", "radius_min");
    require(rmin.has_value(), r, "grains.radius_min is required");
    require(*rmin > 0.0, r, "grains.radius_min must be > 0");
    require_scale(*rmin, r, "grains.radius_min");
    c.grains.radius_min = *rmin;
    c.grains.radius_max = r.number("grains", "radius_max").value_or(*rmin);
    require(c.grains.radius_max >= c.grains.radius_min, r,
            "grains.radius_max must be >= grains.radius_min");
    require(c.grains.radius_max <= b::kMaxRadiusRatio * c.grains.radius_min, r,
            "grains.radius_max must be <= " + num(b::kMaxRadiusRatio) + " x grains.radius_min");
    c.grains.density = r.number("grains", "density").value_or(1.0);
    require(c.grains.density > 0.0, r, "grains.density must be > 0");
    require_scale(c.grains.density, r, "grains.density");
    c.grains.seed = r.integer("grains", "seed").value_or(1);
    require(c.grains.seed >= 0, r, "grains.seed must be >= 0");

    const std::string friction_range = " must be in [0, " + num(b::kMaxFriction) + "]";
    auto mu = r.number("contact", "friction");
    require(mu.has_value(), r, "contact.friction is required");
    require(*mu >= 0.0 && *mu <= b::kMaxFriction, r, "contact.friction" + friction_range);
    c.contact.friction = *mu;
    c.contact.friction_upper = r.number("contact", "friction_upper");
    c.contact.interface = r.number("contact", "interface");
    require(c.contact.friction_upper.has_value() == c.contact.interface.has_value(), r,
            "contact.friction_upper and contact.interface must be given together");
    if (c.contact.friction_upper) {
        require(*c.contact.friction_upper >= 0.0 && *c.contact.friction_upper <= b::kMaxFriction,
                r, "contact.friction_upper" + friction_range);
        require(*c.contact.interface > 0.0 && *c.contact.interface < 1.0, r,
                "contact.interface must be in (0, 1) (a fraction of Ly)");
    }

    if (const toml::node* a = r.find("box", "aspect")) {
        const toml::array* arr = a->as_array();
        require(arr && arr->size() == 3, r, "box.aspect must be an array of 3 numbers");
        for (size_t k = 0; k < 3; ++k) {
            const toml::node& e = *arr->get(k);
            double v = 0.0;
            if (auto f = e.value_exact<double>()) v = *f;
            else if (auto i = e.value_exact<int64_t>()) v = static_cast<double>(*i);
            else r.fail("box.aspect must be an array of 3 numbers");
            require(std::isfinite(v) && v >= b::kMinAspect && v <= b::kMaxAspect, r,
                    "box.aspect entries must be in [" + num(b::kMinAspect) + ", " +
                        num(b::kMaxAspect) + "]");
            c.box.aspect[k] = v;
        }
    }

    c.drive.pressure = r.number("drive", "pressure").value_or(1.0);
    require(c.drive.pressure > 0.0, r, "drive.pressure must be > 0");
    require_scale(c.drive.pressure, r, "drive.pressure");
    c.drive.inertia = r.number("drive", "inertia");
    c.drive.shear_rate = r.number("drive", "shear_rate");
    require(c.drive.inertia.has_value() != c.drive.shear_rate.has_value(), r,
            "give exactly one of drive.inertia and drive.shear_rate");
    if (c.drive.inertia)
        require(*c.drive.inertia > 0.0 && *c.drive.inertia <= b::kMaxInertia, r,
                "drive.inertia must be in (0, " + num(b::kMaxInertia) +
                    "] (above: a dilute gas, not dense flow)");
    if (c.drive.shear_rate) {
        require(*c.drive.shear_rate > 0.0, r, "drive.shear_rate must be > 0");
        require(c.inertia() <= b::kMaxInertia, r,
                "drive.shear_rate = " + num(*c.drive.shear_rate) + " gives I = " +
                    num(c.inertia()) + ", above " + num(b::kMaxInertia) + " (a dilute gas)");
    }
    auto strain = r.number("drive", "strain");
    require(strain.has_value(), r, "drive.strain is required");
    require(*strain > 0.0, r, "drive.strain must be > 0");
    c.drive.strain = *strain;
    c.drive.transient = r.number("drive", "transient");
    if (c.drive.transient)
        require(*c.drive.transient >= 0.0 && *c.drive.transient < c.drive.strain, r,
                "drive.transient must be in [0, drive.strain)");

    c.numerics.dt = r.number("numerics", "dt");
    if (c.numerics.dt) {
        require(*c.numerics.dt > 0.0, r, "numerics.dt must be > 0");
        require(*c.numerics.dt <= b::kMaxDtScale * c.time_unit(), r,
                "numerics.dt must be <= " + num(b::kMaxDtScale) + " t0 = " +
                    num(b::kMaxDtScale * c.time_unit()));
        require(*c.numerics.dt * c.shear_rate() <= b::kMaxStrainPerStep, r,
                "numerics.dt gives a strain of " + num(*c.numerics.dt * c.shear_rate()) +
                    " per step, above " + num(b::kMaxStrainPerStep));
    }
    c.numerics.dt_scale = r.number("numerics", "dt_scale").value_or(c.numerics.dt_scale);
    require(c.numerics.dt_scale > 0.0 && c.numerics.dt_scale <= b::kMaxDtScale, r,
            "numerics.dt_scale must be in (0, " + num(b::kMaxDtScale) + "]");
    c.numerics.stopping_rule =
        r.text("numerics", "stopping_rule").value_or(c.numerics.stopping_rule);
    require(c.numerics.stopping_rule == "stress" || c.numerics.stopping_rule == "impulse" ||
                c.numerics.stopping_rule == "velocity",
            r, "numerics.stopping_rule must be \"stress\", \"impulse\" or \"velocity\"");
    c.numerics.velocity_tolerance =
        r.number("numerics", "velocity_tolerance").value_or(c.numerics.velocity_tolerance);
    require(c.numerics.velocity_tolerance > 0.0 &&
                c.numerics.velocity_tolerance <= b::kMaxVelocityTolerance,
            r,
            "numerics.velocity_tolerance must be in (0, " + num(b::kMaxVelocityTolerance) +
                "] (units of gamma_dot d)");
    const auto check_interval = r.integer("numerics", "residual_check_interval")
                                    .value_or(c.numerics.residual_check_interval);
    require(check_interval >= 1 && check_interval <= b::kMaxSweeps, r,
            "numerics.residual_check_interval must be in [1, " + num(b::kMaxSweeps) + "] (sweeps)");
    c.numerics.residual_check_interval = static_cast<int>(check_interval);
    c.numerics.stress_tolerance =
        r.number("numerics", "stress_tolerance").value_or(c.numerics.stress_tolerance);
    require(c.numerics.stress_tolerance > 0.0 && c.numerics.stress_tolerance < 1.0, r,
            "numerics.stress_tolerance must be in (0, 1)");
    c.numerics.penetration_tolerance =
        r.number("numerics", "penetration_tolerance").value_or(c.numerics.penetration_tolerance);
    require(c.numerics.penetration_tolerance >= 0.0 && c.numerics.penetration_tolerance < 1.0, r,
            "numerics.penetration_tolerance must be in [0, 1) (mean diameters; 0: not checked)");
    c.numerics.skin = r.number("numerics", "skin").value_or(c.numerics.skin);
    require(c.numerics.skin >= 0.0 && c.numerics.skin <= 1.0, r,
            "numerics.skin must be in [0, 1] (mean diameters)");
    const long long threads = r.integer("numerics", "threads").value_or(c.numerics.threads);
    require(threads >= 1 && threads <= b::kMaxThreads, r,
            "numerics.threads must be in [1, " + num(b::kMaxThreads) + "]");
    c.numerics.threads = static_cast<int>(threads);
    c.numerics.tolerance = r.number("numerics", "tolerance").value_or(c.numerics.tolerance);
    require(c.numerics.tolerance > 0.0 && c.numerics.tolerance < 1.0, r,
            "numerics.tolerance must be in (0, 1)");
    c.numerics.tolerance_strain_step = r.number("numerics", "tolerance_strain_step")
                                           .value_or(c.numerics.tolerance_strain_step);
    require(c.numerics.tolerance_strain_step >= 0.0 &&
                c.numerics.tolerance_strain_step <= b::kMaxStrainPerStep,
            r,
            "numerics.tolerance_strain_step must be in [0, " + num(b::kMaxStrainPerStep) +
                "] (a strain per step; 0: a fixed tolerance)");
    const auto sweeps = r.integer("numerics", "max_sweeps").value_or(c.numerics.max_sweeps);
    require(sweeps >= 1 && sweeps <= b::kMaxSweeps, r,
            "numerics.max_sweeps must be in [1, " + num(b::kMaxSweeps) + "]");
    c.numerics.max_sweeps = static_cast<int>(sweeps);
    c.numerics.acceleration = r.text("numerics", "acceleration").value_or(c.numerics.acceleration);
    require(c.numerics.acceleration == "none" || c.numerics.acceleration == "conjugate_gradient", r,
            "numerics.acceleration must be \"none\" or \"conjugate_gradient\"");
    c.numerics.barostat_mass =
        r.number("numerics", "barostat_mass").value_or(c.numerics.barostat_mass);
    require(c.numerics.barostat_mass >= b::kMinBarostatMass &&
                c.numerics.barostat_mass <= b::kMaxBarostatMass,
            r, "numerics.barostat_mass must be in [" + num(b::kMinBarostatMass) + ", " +
                   num(b::kMaxBarostatMass) + "] (total grain masses)");
    c.numerics.overlap_correction =
        r.number("numerics", "overlap_correction").value_or(c.numerics.overlap_correction);
    require(c.numerics.overlap_correction >= 0.0 && c.numerics.overlap_correction <= 1.0, r,
            "numerics.overlap_correction must be in [0, 1]");
    c.numerics.preparation_time =
        r.number("numerics", "preparation_time").value_or(c.numerics.preparation_time);
    require(c.numerics.preparation_time >= 0.0, r, "numerics.preparation_time must be >= 0");

    const long long max_layers =
        std::min(b::kMaxLayers, std::max(1LL, *count / b::kMinGrainsPerLayer));
    const auto layers = r.integer("output", "layers").value_or(c.output.layers);
    require(layers >= 1 && layers <= max_layers, r,
            "output.layers must be in [1, " + num(max_layers) + "] (at most " +
                num(b::kMaxLayers) + " and one layer per " + num(b::kMinGrainsPerLayer) +
                " grains)");
    c.output.layers = static_cast<int>(layers);
    c.output.sample_strain = r.number("output", "sample_strain").value_or(c.output.sample_strain);
    require(c.output.sample_strain > 0.0 && c.output.sample_strain <= c.drive.strain, r,
            "output.sample_strain must be in (0, drive.strain]");
    require(c.drive.strain / c.output.sample_strain <= b::kMaxSamples, r,
            "drive.strain / output.sample_strain gives " +
                num(c.drive.strain / c.output.sample_strain) + " samples, above " +
                num(b::kMaxSamples));
    require(c.drive.strain - c.transient_strain() >=
                b::kMinSteadySamples * c.output.sample_strain * (1.0 - 1e-9),
            r, "drive.strain - drive.transient must span at least " +
                   num(b::kMinSteadySamples) + " x output.sample_strain (an error bar needs " +
                   num(b::kMinSteadySamples) + " samples)");
    c.output.checkpoint_seconds =
        r.number("output", "checkpoint_seconds").value_or(c.output.checkpoint_seconds);
    require(c.output.checkpoint_seconds > 0.0, r, "output.checkpoint_seconds must be > 0");
    c.output.snapshot_strain =
        r.number("output", "snapshot_strain").value_or(c.output.snapshot_strain);
    require(c.output.snapshot_strain >= 0.0, r,
            "output.snapshot_strain must be >= 0 (0: final frame only)");
    require(c.output.snapshot_strain == 0.0 ||
                c.drive.strain / c.output.snapshot_strain <= bounds::kMaxFrames, r,
            "output.snapshot_strain gives more than " + std::to_string(static_cast<long long>(
                bounds::kMaxFrames)) + " frames over drive.strain");
    c.output.contacts = r.boolean("output", "contacts").value_or(c.output.contacts);

    // Last, when every input is known to be sane: the work it implies.
    const Config::StepEstimate steps = c.estimated_steps();
    require(steps.total() <= b::kMaxSteps, r,
            "the run would take about " + num(steps.total()) + " steps (preparation " +
                num(steps.preparation) + ", shear " + num(steps.shear) + "), above " +
                num(b::kMaxSteps) + ": check drive.strain, drive.inertia/shear_rate, "
                "numerics.dt/dt_scale and numerics.preparation_time");
    return c;
}

std::string work_estimate_line(const Config& c) {
    const Config::StepEstimate e = c.estimated_steps();
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "# estimated steps: %.0f (preparation %.0f, shear %.0f), %.3g grain-steps\n",
                  e.total(), e.preparation, e.shear, e.total() * c.grains.count);
    return buf;
}

Config load_config_file(const std::string& path, const std::vector<std::string>& overrides) {
    std::ifstream in(path);
    if (!in) throw ConfigError(path + ": cannot open config file");
    std::stringstream ss;
    ss << in.rdbuf();
    return parse_config(ss.str(), path, overrides);
}

std::string resolved_toml(const Config& c, bool with_writer_keys) {
    std::ostringstream o;
    o.precision(17);
    o << "# Resolved configuration: every key with the value the run used.\n";
    o << "[grains]\ncount = " << c.grains.count << "\nradius_min = " << c.grains.radius_min
      << "\nradius_max = " << c.grains.radius_max << "\ndensity = " << c.grains.density
      << "\nseed = " << c.grains.seed << "\n\n";
    o << "[contact]\nfriction = " << c.contact.friction << "\n";
    if (c.contact.friction_upper)
        o << "friction_upper = " << *c.contact.friction_upper
          << "\ninterface = " << *c.contact.interface << "\n";
    o << "\n[box]\naspect = [" << c.box.aspect[0] << ", " << c.box.aspect[1] << ", "
      << c.box.aspect[2] << "]\n\n";
    o << "[drive]\npressure = " << c.drive.pressure << "\n";
    if (c.drive.inertia) o << "inertia = " << *c.drive.inertia << "\n";
    else o << "shear_rate = " << *c.drive.shear_rate << "\n";
    o << "strain = " << c.drive.strain << "\ntransient = " << c.transient_strain() << "\n";
    o << "# derived: shear_rate = " << c.shear_rate() << ", inertia = " << c.inertia()
      << ", mean diameter = " << c.mean_diameter() << "\n\n";
    o << "[numerics]\ndt = " << c.time_step() << "\ndt_scale = " << c.numerics.dt_scale
      << "\nstopping_rule = \"" << c.numerics.stopping_rule << "\""
      << "\nstress_tolerance = " << c.numerics.stress_tolerance
      << "\npenetration_tolerance = " << c.numerics.penetration_tolerance
      << "\ntolerance = " << c.numerics.tolerance
      << "\ntolerance_strain_step = " << c.numerics.tolerance_strain_step
      << "\n# derived: impulse tolerance while shearing = " << c.shear_tolerance()
      << "\nvelocity_tolerance = " << c.numerics.velocity_tolerance
      << "\nresidual_check_interval = " << c.numerics.residual_check_interval
      << "\nmax_sweeps = " << c.numerics.max_sweeps
      << "\nacceleration = \"" << c.numerics.acceleration << "\""
      << "\nskin = " << c.numerics.skin
      << "\nbarostat_mass = " << c.numerics.barostat_mass
      << "\noverlap_correction = " << c.numerics.overlap_correction
      << "\npreparation_time = " << c.numerics.preparation_time << "\n\n";
    o << "[output]\nlayers = " << c.output.layers << "\nsample_strain = " << c.output.sample_strain
      << "\ncheckpoint_seconds = " << c.output.checkpoint_seconds << "\n";
    if (with_writer_keys)
        o << "snapshot_strain = " << c.output.snapshot_strain
          << "\ncontacts = " << (c.output.contacts ? "true" : "false") << "\n";
    return o.str();
}

}  // namespace granular
