#include "studies/study.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "common/errors.hpp"
#include "common/format.hpp"
#include "io/design_config.hpp"
#include "io/strict_yaml.hpp"

namespace crest::studies {

using namespace components;
using namespace crone;
using io::PathRelativeTo;
namespace {

namespace fs = std::filesystem;

// Absolute: the run files written elsewhere name them.
fs::path Relative(const fs::path& file, const std::string& path) {
  return fs::absolute(PathRelativeTo(file, path)).lexically_normal();
}

// 17 significant digits: a written file reads back to the same doubles.
std::string N(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

std::string Quoted(const fs::path& p) { return "\"" + p.string() + "\""; }

std::string ControllerLine(const StudyConfig& study, double p) {
  return "controller: { design: " + Quoted(study.design) + ", gamma: " + N(study.gamma) +
         ", p: " + N(p) + " }\n";
}

void CheckFraction(double v, const std::string& what) {
  if (!(std::isfinite(v) && v >= 0.0 && v <= 1.0))
    throw InvalidSpec(what + " = " + FormatNumber(v) + " outside [0, 1]");
}

}  // namespace

StudyConfig LoadStudyConfig(const fs::path& file) {
  io::Source source{file.string()};
  io::StrictMap m(io::LoadYamlFile(file, source), "", source);
  StudyConfig s;
  s.file = file;
  s.stage = Relative(file, m.String("stage"));
  if (const std::string why = TextFileProblem(s.stage); !why.empty())
    m.Fail("stage", "stage = " + s.stage.string() + ": " + why);
  s.design = Relative(file, m.String("design"));
  const io::DesignConfig design = io::LoadDesignConfig(s.design);
  if (design.reset.strategy == crone::ResetStrategy::kNone)
    m.Fail("design", s.design.string() + " has no reset (strategy none): nothing to study");
  if (!design.plant_model)
    m.Fail("design",
           s.design.string() + " has no plant model: the studies need one to certify and emulate");
  s.sample_rate_hz = design.sample_rate_hz;
  if (m.Has("emulator")) {
    s.emulator = Relative(file, m.String("emulator"));
    if (const std::string why = TextFileProblem(*s.emulator); !why.empty())
      m.Fail("emulator", "emulator = " + s.emulator->string() + ": " + why);
  }
  s.gamma = m.Number("gamma", design.reset.gamma);
  if (!(s.gamma >= 0.0 && s.gamma <= 1.0))
    m.Fail("gamma", "gamma = " + FormatNumber(s.gamma) + " outside [0, 1]");
  auto fractions = [](io::StrictMap& map, std::vector<double>& out) {
    if (!map.Has("p")) return;
    out = map.Numbers("p");
    if (out.empty()) map.Fail("p", map.PathOf("p") + " needs at least one value");
    for (double v : out)
      if (!(v >= 0.0 && v <= 1.0))
        map.Fail("p", map.PathOf("p") + " entry " + FormatNumber(v) + " outside [0, 1]");
  };
  if (auto t = m.OptionalMap("tracking")) {
    fractions(*t, s.tracking.p);
    io::StrictMap scan = t->Map("scan");
    s.tracking.scan = ReadReference(scan, s.sample_rate_hz, "scan");
    if (s.tracking.scan.kind != ReferenceKind::kScan)
      scan.Fail("kind", scan.PathOf("kind") + " must be scan (or left out)");
    scan.Finish();
    if (auto f = t->OptionalMap("feedforward")) {
      const std::string from = f->String("from", "plant");
      if (from == "none") {
        s.tracking.feedforward = false;
      } else {
        // Checked as the controller will read it, against the design's plant.
        io::ControllerFile plant_only;
        plant_only.basis =
            io::CertificationBasis{crone::Zpk(), design.plant, {}, design.plant_data_file.string()};
        const FeedforwardParams ff = ReadFeedforward(*f, plant_only);
        s.tracking.feedforward_from_plant = from == "plant";
        if (from == "plant" && f->Has("advance_s")) s.tracking.feedforward_advance_s = ff.advance_s;
        s.tracking.feedforward_manual = ff;
      }
      f->Finish();
    }
    s.tracking.tail_s = t->Number("tail_s", s.tracking.tail_s);
    if (!(s.tracking.tail_s >= 0.0)) t->Fail("tail_s", t->PathOf("tail_s") + " must be >= 0");
    t->Finish();
  }
  if (auto n = m.OptionalMap("noise")) {
    fractions(*n, s.noise.p);
    if (n->Has("freq_hz")) s.noise.freq_hz = n->Numbers("freq_hz");
    auto positive = [&](const char* key, double& v, bool zero_ok) {
      v = n->Number(key, v);
      if (!(std::isfinite(v) && (v > 0.0 || (zero_ok && v == 0.0)))) {
        n->Fail(key, n->PathOf(key) + " = " + FormatNumber(v) +
                         (zero_ok ? " must be >= 0" : " must be positive"));
      }
    };
    positive("amplitude_m", s.noise.amplitude_m, false);
    positive("settle_s", s.noise.settle_s, true);
    positive("duration_s", s.noise.duration_s, false);
    positive("grid_hz", s.noise.grid_hz, false);
    try {
      CheckStudy(s, "");
    } catch (const InvalidSpec& e) {
      n->Fail("freq_hz", file.string() + ": noise: " + e.what());
    }
    n->Finish();
  }
  m.Finish();
  return s;
}

void CheckStudy(const StudyConfig& s, const std::string& origin) {
  const std::string o = origin.empty() ? "" : origin + ": ";
  CheckFraction(s.gamma, o + "gamma");
  for (double p : s.tracking.p) CheckFraction(p, o + "tracking p");
  for (double p : s.noise.p) CheckFraction(p, o + "noise p");
  if (s.tracking.p.empty() || s.noise.p.empty())
    throw InvalidSpec(o + "p needs at least one value");
  const NoiseStudy& n = s.noise;
  if (!(n.grid_hz > 0.0) || !std::isfinite(n.grid_hz))
    throw InvalidSpec(o + "grid_hz = " + FormatNumber(n.grid_hz) + " must be positive");
  if (n.freq_hz.empty()) throw InvalidSpec(o + "freq_hz needs at least one frequency");
  for (double f : n.freq_hz) {
    if (!(f > 0.0 && f < s.sample_rate_hz / 2.0)) {
      throw InvalidSpec(o + "frequency " + FormatNumber(f) + " Hz is outside (0, Nyquist = " +
                        FormatNumber(s.sample_rate_hz / 2.0) + " Hz)");
    }
    const double cycles = f / n.grid_hz;
    if (std::abs(cycles - std::round(cycles)) > 1e-9 * cycles) {
      throw InvalidSpec(o + "frequency " + FormatNumber(f) +
                        " Hz is not a multiple of grid_hz = " + FormatNumber(n.grid_hz) +
                        " Hz (the sine would be snapped to another frequency)");
    }
  }
  const double segment = s.sample_rate_hz / n.grid_hz;
  if (std::abs(segment - std::round(segment)) > 1e-9 * segment) {
    throw InvalidSpec(o + "grid_hz = " + FormatNumber(n.grid_hz) +
                      " Hz: " + FormatNumber(s.sample_rate_hz) +
                      " Hz / grid_hz must be a whole number of samples");
  }
  if (!(n.amplitude_m > 0.0) || !std::isfinite(n.amplitude_m))
    throw InvalidSpec(o + "amplitude_m = " + FormatNumber(n.amplitude_m) + " must be positive");
  if (!(n.duration_s > 0.0) || !std::isfinite(n.duration_s))
    throw InvalidSpec(o + "duration_s = " + FormatNumber(n.duration_s) + " must be positive");
  if (!(n.settle_s >= 0.0) || !std::isfinite(n.settle_s))
    throw InvalidSpec(o + "settle_s = " + FormatNumber(n.settle_s) + " must be >= 0");
}

std::string TrackingControllerYaml(const StudyConfig& study, double p) {
  const ReferenceParams& r = study.tracking.scan;
  const TrackingStudy& t = study.tracking;
  std::ostringstream y;
  y << "# written by crest experiment tracking: " << study.file.string() << ", p = " << N(p) << "\n"
    << ControllerLine(study, p) << "reference: { kind: scan, amplitude_m: " << N(r.amplitude_m)
    << ", cycles: " << r.cycles << ", velocity_m_s: " << N(r.velocity_m_s)
    << ", acceleration_m_s2: " << N(r.acceleration_m_s2) << ", jerk_m_s3: " << N(r.jerk_m_s3)
    << ", snap_m_s4: " << N(r.snap_m_s4) << ", dwell_s: " << N(r.dwell_s) << " }\n";
  if (t.feedforward && t.feedforward_from_plant) {
    y << "feedforward: { from: plant"
      << (t.feedforward_advance_s ? ", advance_s: " + N(*t.feedforward_advance_s) : "") << " }\n";
  } else if (t.feedforward) {
    const FeedforwardParams& f = t.feedforward_manual;
    y << "feedforward: { from: manual, mass: " << N(f.mass) << ", damping: " << N(f.damping)
      << ", stiffness: " << N(f.stiffness) << ", gain: " << N(f.gain)
      << ", advance_s: " << N(f.advance_s) << " }\n";
  }
  y << "excitation_from_identifier: false\nloop_signals_block: 100\n";
  return y.str();
}

std::string NoiseControllerYaml(const StudyConfig& study, double p) {
  std::ostringstream y;
  y << "# written by crest experiment noise: " << study.file.string() << ", p = " << N(p) << "\n"
    << ControllerLine(study, p)
    << "reference: { kind: none }\nexcitation_from_identifier: true\nloop_signals_block: 100\n";
  return y.str();
}

IdentifierParams NoiseIdentifier(const StudyConfig& study, double f_hz) {
  IdentifierParams p;
  p.method = "stepped";
  p.frequencies_hz = {f_hz};
  p.amplitude_m = study.noise.amplitude_m;
  p.settle_cycles = 0;
  p.measure_cycles = 1;
  p.base_hz = study.noise.grid_hz;
  p.settle_s = study.noise.settle_s;
  p.measure_s = study.noise.duration_s;
  p.start_s = 0.0;
  return p;
}

uint64_t TrackingSamples(const StudyConfig& study) {
  const ReferenceParams& r = study.tracking.scan;
  const Trajectory scan = Trajectory::TriangularScan(
      r.amplitude_m, r.cycles, {r.velocity_m_s, r.acceleration_m_s2, r.jerk_m_s3, r.snap_m_s4},
      r.dwell_s);
  return static_cast<uint64_t>(
      std::ceil((scan.duration() + study.tracking.tail_s) * study.sample_rate_hz));
}

TrackingFigures TrackingFiguresOf(std::span<const LoopSample> record) {
  TrackingFigures f;
  double sum2 = 0.0;
  for (const LoopSample& s : record) {
    const double e = s.r - s.y;
    sum2 += e * e;
    f.max_error_m = std::max(f.max_error_m, std::abs(e));
    f.max_abs_u = std::max(f.max_abs_u, std::abs(s.u));
    f.resets += s.reset ? 1 : 0;
  }
  f.samples = record.size();
  f.rms_error_m = record.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(record.size()));
  return f;
}

double OutputPower(std::span<const LoopSample> record, uint64_t first_k, uint64_t count) {
  double sum2 = 0.0;
  uint64_t n = 0;
  for (const LoopSample& s : record) {
    if (s.k < first_k || s.k >= first_k + count) continue;
    sum2 += s.y * s.y;
    ++n;
  }
  if (n != count) {
    throw InvalidSpec("the record has " + std::to_string(n) + " of the " + std::to_string(count) +
                      " samples from " + std::to_string(first_k) + " the power is measured over");
  }
  return sum2 / static_cast<double>(n);
}

double PowerReductionDb(double reference_power, double other_power) {
  return 10.0 * std::log10(reference_power / other_power);
}

}  // namespace crest::studies
