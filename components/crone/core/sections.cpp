#include "crone/core/sections.hpp"

#include <algorithm>
#include <sstream>

#include "common/errors.hpp"

namespace crest::crone {
namespace {

// One real root or one conjugate pair.
struct RootGroup {
  Complex root;  // the member with Im >= 0
  int size = 1;
  double LogModulus() const {
    return root == Complex(0.0, 0.0) ? -1e300 : std::log(std::abs(root));
  }
};

std::vector<RootGroup> GroupRoots(const std::vector<Complex>& roots) {
  std::vector<RootGroup> groups;
  for (const Complex& r : roots) {
    if (r.imag() == 0.0) {
      groups.push_back({r, 1});
    } else if (r.imag() > 0.0) {
      groups.push_back({r, 2});  // Zpk guarantees the conjugate is present.
    }
  }
  std::sort(groups.begin(), groups.end(),
            [](const RootGroup& a, const RootGroup& b) { return a.LogModulus() < b.LogModulus(); });
  return groups;
}

// Coefficients {s^2, s, 1} of the normalised factor of a root group.
std::array<double, 3> Factor(const RootGroup& g) {
  if (g.size == 1) {
    if (g.root == Complex(0.0, 0.0)) return {0.0, 1.0, 0.0};
    return {0.0, -1.0 / g.root.real(), 1.0};
  }
  const double modulus2 = std::norm(g.root);
  return {1.0 / modulus2, -2.0 * g.root.real() / modulus2, 1.0};
}

// Product of two polynomials {s^2, s, 1} whose product has degree <= 2 (a section never holds more
// than two roots of a kind).
std::array<double, 3> Multiply(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[0] * b[2] + a[1] * b[1] + a[2] * b[0], a[1] * b[2] + a[2] * b[1], a[2] * b[2]};
}

struct PoleSlot {
  std::vector<RootGroup> poles;
  std::vector<RootGroup> zeros;
  int capacity() const {
    int n = 0;
    for (const auto& p : poles) n += p.size;
    for (const auto& z : zeros) n -= z.size;
    return n;
  }
  double LogModulus() const {
    double sum = 0.0;
    for (const auto& p : poles) sum += p.LogModulus();
    return sum / static_cast<double>(poles.size());
  }
};

Complex EvaluatePolynomial(const std::array<double, 3>& c, Complex s) {
  return (c[0] * s + c[1]) * s + c[2];
}

}  // namespace

Complex Section::Evaluate(double omega_rad_s) const {
  const Complex s(0.0, omega_rad_s);
  return EvaluatePolynomial(num, s) / EvaluatePolynomial(den, s);
}

int Cascade::order() const {
  int n = 0;
  for (const auto& s : sections) n += s.order();
  return n;
}

Complex Cascade::Evaluate(double omega_rad_s) const {
  Complex h(gain, 0.0);
  for (const auto& s : sections) h *= s.Evaluate(omega_rad_s);
  return h * std::polar(1.0, -omega_rad_s * delay_s);
}

Cascade ToCascade(const Zpk& zpk) {
  if (zpk.relative_degree() < 0) {
    std::ostringstream msg;
    msg << "transfer function with " << zpk.zeros().size() << " zeros and " << zpk.poles().size()
        << " poles is improper and has no realisation as proper sections";
    throw InvalidSpec(msg.str());
  }
  std::vector<PoleSlot> slots;
  for (const RootGroup& g : GroupRoots(zpk.poles())) slots.push_back({{g}, {}});

  for (const RootGroup& z : GroupRoots(zpk.zeros())) {
    auto nearest = [&](int needed) {
      int best = -1;
      for (int i = 0; i < static_cast<int>(slots.size()); ++i) {
        if (slots[i].capacity() < needed) continue;
        if (best < 0 || std::abs(slots[i].LogModulus() - z.LogModulus()) <
                            std::abs(slots[best].LogModulus() - z.LogModulus()))
          best = i;
      }
      return best;
    };
    int slot = nearest(z.size);
    if (slot < 0) {
      // A conjugate pair of zeros and only real poles left: merge the two free real-pole slots
      // nearest to the pair into one second-order slot.
      std::vector<int> free_real;
      for (int i = 0; i < static_cast<int>(slots.size()); ++i)
        if (slots[i].capacity() == 1 && slots[i].zeros.empty()) free_real.push_back(i);
      std::sort(free_real.begin(), free_real.end(), [&](int a, int b) {
        return std::abs(slots[a].LogModulus() - z.LogModulus()) <
               std::abs(slots[b].LogModulus() - z.LogModulus());
      });
      if (free_real.size() < 2)
        throw InvalidSpec("transfer function cannot be split into proper sections");
      const int keep = std::min(free_real[0], free_real[1]);
      const int drop = std::max(free_real[0], free_real[1]);
      slots[keep].poles.push_back(slots[drop].poles.front());
      slots.erase(slots.begin() + drop);
      slot = keep;
    }
    slots[slot].zeros.push_back(z);
  }

  Cascade cascade;
  cascade.gain = zpk.NormalizedGain();
  cascade.delay_s = zpk.delay_s();
  for (const PoleSlot& slot : slots) {
    auto product = [](const std::vector<RootGroup>& groups) {
      std::array<double, 3> c{0.0, 0.0, 1.0};
      for (const RootGroup& g : groups) c = Multiply(c, Factor(g));
      return c;
    };
    cascade.sections.push_back({product(slot.zeros), product(slot.poles)});
  }
  return cascade;
}

Complex DiscreteSection::Evaluate(double omega_rad_s, double sample_time_s) const {
  const Complex zi = std::polar(1.0, -omega_rad_s * sample_time_s);  // z^-1
  return (b0 + zi * (b1 + zi * b2)) / (1.0 + zi * (a1 + zi * a2));
}

Complex DiscreteCascade::Evaluate(double omega_rad_s) const {
  Complex h(gain, 0.0);
  for (const auto& s : sections) h *= s.Evaluate(omega_rad_s, sample_time_s);
  return h;
}

double TustinConstant(double sample_time_s, std::optional<double> prewarp_rad_s) {
  if (!std::isfinite(sample_time_s) || sample_time_s <= 0.0) {
    std::ostringstream msg;
    msg << "sample time " << sample_time_s << " s must be positive";
    throw InvalidSpec(msg.str());
  }
  if (!prewarp_rad_s) return 2.0 / sample_time_s;
  const double wp = *prewarp_rad_s;
  if (!std::isfinite(wp) || wp <= 0.0 || wp * sample_time_s >= kPi) {
    std::ostringstream msg;
    msg << "prewarp frequency " << RadSToHz(wp) << " Hz must be positive and below Nyquist ("
        << 0.5 / sample_time_s << " Hz)";
    throw InvalidSpec(msg.str());
  }
  return wp / std::tan(wp * sample_time_s / 2.0);
}

DiscreteCascade Tustin(const Cascade& cascade, double sample_time_s,
                       std::optional<double> prewarp_rad_s) {
  if (cascade.delay_s != 0.0) throw InvalidSpec("a cascade with a delay cannot be discretised");
  const double c = TustinConstant(sample_time_s, prewarp_rad_s);
  DiscreteCascade out;
  out.gain = cascade.gain;
  out.sample_time_s = sample_time_s;
  for (const Section& s : cascade.sections) {
    // Multiply numerator and denominator by (1 + z^-1)^2 (second order) and collect powers of
    // z^-1; a first-order section has zero s^2 coefficients, and its (1 + z^-1) factor is common
    // to numerator and denominator and cancels.
    auto map = [c](const std::array<double, 3>& p, bool second_order) -> std::array<double, 3> {
      if (second_order) {
        const double c2 = c * c;
        return {p[0] * c2 + p[1] * c + p[2], 2.0 * (p[2] - p[0] * c2), p[0] * c2 - p[1] * c + p[2]};
      }
      return {p[1] * c + p[2], p[2] - p[1] * c, 0.0};
    };
    const bool second = s.den[0] != 0.0 || s.num[0] != 0.0;
    const auto b = map(s.num, second);
    const auto a = map(s.den, second);
    out.sections.push_back({b[0] / a[0], b[1] / a[0], b[2] / a[0], a[1] / a[0], a[2] / a[0]});
  }
  return out;
}

}  // namespace crest::crone
