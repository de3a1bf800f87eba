#include "armd/core/elliptic_design.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace armd {

namespace {

using Complex = std::complex<double>;
constexpr double kPi = 3.141592653589793;

// K(1 - p) computed from p without forming 1 - p (AGM of 1 and sqrt(p)).
double ellipticKComplement(double p) {
  double a = 1.0, b = std::sqrt(p);
  for (int i = 0; i < 64 && std::abs(a - b) > 1e-16 * a; ++i) {
    const double next = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = next;
  }
  return kPi / (2.0 * a);
}

// Carlson's symmetric integral R_F(x, y, z) by duplication.
double carlsonRf(double x, double y, double z) {
  double ave = 0.0, dx = 0.0, dy = 0.0, dz = 0.0;
  for (int i = 0; i < 100; ++i) {
    const double sx = std::sqrt(x), sy = std::sqrt(y), sz = std::sqrt(z);
    const double lambda = sx * (sy + sz) + sy * sz;
    x = 0.25 * (x + lambda);
    y = 0.25 * (y + lambda);
    z = 0.25 * (z + lambda);
    ave = (x + y + z) / 3.0;
    dx = (ave - x) / ave;
    dy = (ave - y) / ave;
    dz = (ave - z) / ave;
    if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) < 1e-4) break;
  }
  const double e2 = dx * dy - dz * dz, e3 = dx * dy * dz;
  return (1.0 + (e2 / 24.0 - 0.1 - 3.0 / 44.0 * e3) * e2 + e3 / 14.0) / std::sqrt(ave);
}

// F(phi | 1 - p), with 1 - (1 - p) sin^2 phi formed as cos^2 phi + p sin^2 phi.
double ellipticFComplement(double phi, double p) {
  const double s = std::sin(phi), c = std::cos(phi);
  return s * carlsonRf(c * c, c * c + p * s * s, 1.0);
}

// 10^x - 1 without cancellation for small x.
double pow10m1(double x) { return std::expm1(x * std::log(10.0)); }

// Solves the degree equation N K'(m)/K(m) = K'(m1)/K(m1) for m with nomes (Orfanidis, eq. 49).
double ellipticDegree(int n, double m1) {
  const double q1 = std::exp(-kPi * ellipticKComplement(m1) / ellipticK(m1));
  const double q = std::pow(q1, 1.0 / n);
  double num = 0.0, den = 1.0;
  for (int k = 0; k <= 7; ++k) num += std::pow(q, k * (k + 1));
  for (int k = 1; k <= 8; ++k) den += 2.0 * std::pow(q, k * k);
  return 16.0 * q * std::pow(num / den, 4);
}

// Normalised analog elliptic prototype: zeros, poles, gain.
void analogPrototype(int n, double rp_db, double rs_db, std::vector<Complex>* z, std::vector<Complex>* p,
                     double* k) {
  z->clear();
  p->clear();
  const double eps_sq = pow10m1(0.1 * rp_db);
  if (n == 1) {
    const double pole = -std::sqrt(1.0 / eps_sq);
    p->push_back(pole);
    *k = -pole;
    return;
  }
  const double eps = std::sqrt(eps_sq);
  const double m1 = eps_sq / pow10m1(0.1 * rs_db);  // k1^2, the discrimination parameter squared
  const double k1 = ellipticK(m1);
  const double m = ellipticDegree(n, m1);
  const double capk = ellipticK(m);
  const double tiny = 2.220446049250313e-16;

  std::vector<double> s, c, d;
  for (int j = 1 - n % 2; j < n; j += 2) {
    double sj, cj, dj;
    jacobiSnCnDn(j * capk / n, m, &sj, &cj, &dj);
    s.push_back(sj);
    c.push_back(cj);
    d.push_back(dj);
    if (std::abs(sj) > tiny) z->push_back(Complex(0.0, 1.0 / (std::sqrt(m) * sj)));
  }
  const std::size_t nz = z->size();
  for (std::size_t i = 0; i < nz; ++i) z->push_back(std::conj((*z)[i]));

  // v0 from sc(r, 1 - m1) = 1/eps: r = F(atan(1/eps) | 1 - m1).
  const double r = ellipticFComplement(std::atan(1.0 / eps), m1);
  const double v0 = capk * r / (n * k1);
  double sv, cv, dv;
  jacobiSnCnDn(v0, 1.0 - m, &sv, &cv, &dv);
  std::vector<Complex> poles;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double den = 1.0 - (d[i] * sv) * (d[i] * sv);
    poles.push_back(-Complex(c[i] * d[i] * sv * cv, s[i] * dv) / den);
  }
  double norm = 0.0;
  for (const Complex& x : poles) norm += std::norm(x);
  *p = poles;
  for (const Complex& x : poles) {
    if (n % 2 == 0 || std::abs(x.imag()) > tiny * std::sqrt(norm)) p->push_back(std::conj(x));
  }
  Complex num = 1.0, den = 1.0;
  for (const Complex& x : *p) num *= -x;
  for (const Complex& x : *z) den *= -x;
  *k = (num / den).real();
  if (n % 2 == 0) *k /= std::sqrt(1.0 + eps_sq);
}

struct Root {
  Complex value;
  bool used = false;
};

// Splits roots into one representative per conjugate pair (imag > 0) and real roots.
void splitRoots(const std::vector<Complex>& roots, std::vector<Root>* pairs, std::vector<Root>* reals) {
  for (const Complex& r : roots) {
    if (std::abs(r.imag()) <= 1e-12 * std::max(1.0, std::abs(r))) {
      reals->push_back({Complex(r.real(), 0.0)});
    } else if (r.imag() > 0.0) {
      pairs->push_back({r});
    }
  }
}

std::array<double, 3> quadratic(const Complex& r) { return {1.0, -2.0 * r.real(), std::norm(r)}; }

// The unused root nearest `to`, marked used; nullptr if none is left.
Root* takeNearest(std::vector<Root>* roots, const Complex& to) {
  Root* best = nullptr;
  for (Root& r : *roots) {
    if (!r.used && (!best || std::abs(r.value - to) < std::abs(best->value - to))) best = &r;
  }
  if (best) best->used = true;
  return best;
}

}  // namespace

double ellipticK(double m) { return ellipticKComplement(1.0 - m); }

void jacobiSnCnDn(double u, double m, double* sn, double* cn, double* dn) {
  if (m < 1e-9) {  // small-parameter expansion (A&S 16.13)
    const double t = std::sin(u), b = std::cos(u), ai = 0.25 * m * (u - t * b);
    *sn = t - ai * b;
    *cn = b + ai * t;
    *dn = 1.0 - 0.5 * m * t * t;
    return;
  }
  if (m >= 0.9999999999) {  // parameter-near-one expansion (A&S 16.15)
    double ai = 0.25 * (1.0 - m);
    const double b = std::cosh(u), t = std::tanh(u), phi = 1.0 / b, twon = b * std::sinh(u);
    *sn = t + ai * (twon - u) / (b * b);
    ai *= t * phi;
    *cn = phi - ai * (twon - u);
    *dn = phi + ai * (twon + u);
    return;
  }
  // Descending Landen transformation / AGM (A&S 16.4).
  double a[10], c[10];
  a[0] = 1.0;
  double b = std::sqrt(1.0 - m);
  c[0] = std::sqrt(m);
  double twon = 1.0;
  int i = 0;
  while (std::abs(c[i] / a[i]) > 1.1e-16 && i < 8) {
    const double ai = a[i];
    ++i;
    c[i] = 0.5 * (ai - b);
    const double t = std::sqrt(ai * b);
    a[i] = 0.5 * (ai + b);
    b = t;
    twon *= 2.0;
  }
  double phi = twon * a[i] * u;
  double prev = phi;
  for (; i > 0; --i) {
    const double t = c[i] * std::sin(phi) / a[i];
    prev = phi;
    phi = 0.5 * (std::asin(t) + phi);
  }
  *sn = std::sin(phi);
  *cn = std::cos(phi);
  *dn = *cn / std::cos(prev - phi);
}

double ellipticF(double phi, double m) {
  const double s = std::sin(phi), c = std::cos(phi);
  return s * carlsonRf(c * c, 1.0 - m * s * s, 1.0);
}

bool designEllipticLowpass(const EllipticSpec& spec, double rate_hz, SosCoefficients* out) {
  *out = SosCoefficients{};
  if (spec.order < 1 || spec.order > 2 * kMaxSosSections) return false;
  if (!(spec.passband_ripple_db > 0.0) || !(spec.stopband_attenuation_db > spec.passband_ripple_db)) return false;
  if (!(spec.cutoff_hz > 0.0) || !(spec.cutoff_hz < 0.5 * rate_hz)) return false;

  std::vector<Complex> z, p;
  double k = 0.0;
  analogPrototype(spec.order, spec.passband_ripple_db, spec.stopband_attenuation_db, &z, &p, &k);

  // Pre-warped cut-off and bilinear transform (as SciPy with fs = 2: s = 4 (z - 1)/(z + 1)).
  const double warped = 4.0 * std::tan(kPi * spec.cutoff_hz / rate_hz);
  const double fs2 = 4.0;
  Complex num = 1.0, den = 1.0;
  for (Complex& x : z) {
    x *= warped;
    num *= fs2 - x;
    x = (fs2 + x) / (fs2 - x);
  }
  for (Complex& x : p) {
    x *= warped;
    den *= fs2 - x;
    x = (fs2 + x) / (fs2 - x);
  }
  k *= std::pow(warped, static_cast<double>(p.size() - z.size()));
  k *= (num / den).real();
  while (z.size() < p.size()) z.push_back(-1.0);  // zeros at infinity map to z = -1

  std::vector<Root> pole_pairs, pole_reals, zero_pairs, zero_reals;
  splitRoots(p, &pole_pairs, &pole_reals);
  splitRoots(z, &zero_pairs, &zero_reals);

  struct Section {
    std::array<double, 3> b, a;
    double radius;
  };
  std::vector<Section> sections;
  // Poles nearest the unit circle first, each with its nearest remaining zeros.
  std::sort(pole_pairs.begin(), pole_pairs.end(),
            [](const Root& l, const Root& r) { return std::abs(l.value) > std::abs(r.value); });
  for (const Root& pole : pole_pairs) {
    Section sec{{}, quadratic(pole.value), std::abs(pole.value)};
    if (Root* zero = takeNearest(&zero_pairs, pole.value)) {
      sec.b = quadratic(zero->value);
    } else {  // two real zeros
      Root* z1 = takeNearest(&zero_reals, pole.value);
      Root* z2 = takeNearest(&zero_reals, pole.value);
      if (!z1 || !z2) return false;
      const double r1 = z1->value.real(), r2 = z2->value.real();
      sec.b = {1.0, -(r1 + r2), r1 * r2};
    }
    sections.push_back(sec);
  }
  for (const Root& pole : pole_reals) {  // first-order sections
    Root* zero = takeNearest(&zero_reals, pole.value);
    if (!zero) return false;
    sections.push_back({{1.0, -zero->value.real(), 0.0}, {1.0, -pole.value.real(), 0.0}, std::abs(pole.value)});
  }
  if (static_cast<int>(sections.size()) > kMaxSosSections) return false;
  std::sort(sections.begin(), sections.end(), [](const Section& l, const Section& r) { return l.radius < r.radius; });
  out->count = static_cast<int>(sections.size());
  for (int s = 0; s < out->count; ++s) {
    const double gain = s == 0 ? k : 1.0;
    out->sections[s] = {gain * sections[s].b[0], gain * sections[s].b[1], gain * sections[s].b[2],
                        sections[s].a[0],        sections[s].a[1],        sections[s].a[2]};
  }
  // Numbers the design cannot honour in double precision (a cut-off far below the rate, a
  // vanishing ripple) give poles on or outside the unit circle or a broken pass-band: such
  // a "filter" is refused rather than run (issue 11).
  for (int s = 0; s < out->count; ++s) {
    const auto& c = out->sections[s];
    for (double v : c)
      if (!std::isfinite(v)) return false;
    const double a1 = c[4], a2 = c[5];
    if (!(std::abs(a2) < 1.0 - 1e-12 && std::abs(a1) < 1.0 + a2 - 1e-12)) return false;  // stability triangle
  }
  const double dc_db = 20.0 * std::log10(std::abs(out->dcGain()));
  if (!(std::abs(dc_db) <= spec.passband_ripple_db + 1e-6)) return false;
  const double delay_s = out->groupDelayS(0.0, rate_hz);
  if (!std::isfinite(delay_s) || !(delay_s > 0.0)) return false;
  // Pass-band edge within the ripple; at Nyquist (analog infinity) at least the attenuation.
  if (!(out->magnitudeDb(spec.cutoff_hz, rate_hz) >= -spec.passband_ripple_db - 1e-3)) return false;
  if (!(out->magnitudeDb(0.5 * rate_hz * (1.0 - 1e-9), rate_hz) <= -spec.stopband_attenuation_db + 0.5)) return false;
  return true;
}

}  // namespace armd
