#include "ect/sim/dpm/dem.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <sstream>
#include <type_traits>

#include "ect/core/error.hpp"

namespace ect::sim::dpm {

// Parameters of the contact kernels, fixed for a run.
struct ContactKernel {
  bool thesis = true;
  bool limit = false;
  double kn = 0, kt = 0, mu = 0, dt = 0;
  double cn = 0, ct = 0;  // thesis damping factors
  double gn = 0, gt = 0;  // LAMMPS damping per unit mass
};

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoSevenths = 2.0 / 7.0;

// -2 ln(e) / sqrt(pi^2 + ln^2 e): eta = factor * sqrt(m k)   (thesis eq. 2.21, 2.24)
double damping_factor(double e) {
  const double l = std::log(e);
  return -2.0 * l / std::sqrt(kPi * kPi + l * l);
}

bool finite3(const std::array<double, 3>& a) {
  return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]);
}

std::string particle_label(const ParticleStore& p, std::size_t i) {
  std::ostringstream os;
  os << "particle " << i;
  if (i < p.id.size()) os << " (id " << p.id[i] << ")";
  return os.str();
}

// Minimum image of a displacement d on an axis of length L (|d| < L: centres are in the box).
inline double min_image(double d, double len, bool periodic) {
  if (periodic) {
    if (d > 0.5 * len)
      d -= len;
    else if (d < -0.5 * len)
      d += len;
  }
  return d;
}

// Back into [lo, hi) after a move on a periodic axis (one period at most; a particle that
// jumps further is caught by the box check of the list build).
inline double wrap_into(double v, double lo, double hi, double len) {
  if (v >= hi) {
    v -= len;
    if (v < lo) v = lo;  // round-off of hi - len
  } else if (v < lo) {
    v += len;
    if (v >= hi) v = lo;  // lo - tiny + len rounds to hi, which is lo in the periodic box
  }
  return v;
}

// The cells next to cell c (itself included) along one axis of n cells. A periodic axis wraps;
// with fewer than 3 cells there, every cell is listed once (no pair is found twice).
inline int neighbour_cells(int c, int n, bool periodic, int out[3]) {
  if (periodic && n < 3) {
    for (int k = 0; k < n; ++k) out[k] = k;
    return n;
  }
  int count = 0;
  for (int d = -1; d <= 1; ++d) {
    int q = c + d;
    if (periodic)
      q = (q + n) % n;
    else if (q < 0 || q >= n)
      continue;
    out[count++] = q;
  }
  return count;
}

struct ContactResult {
  double fx, fy, fz;  // force on a
  double cx, cy, cz;  // n_ab x F_t (torque on a is R_a c)
};

// One contact of a with b. n: unit normal from a to b; overlap > 0; vr = v_a - v_b;
// W = R_a w_a + R_b w_b; h = tangential history; n0 = previous normal (thesis model; all zero
// at the first touch); rotate = false when the normal cannot change (plane walls).
inline ContactResult contact(const ContactKernel& K, double nx, double ny, double nz, double overlap, double vrx,
                             double vry, double vrz, double Wx, double Wy, double Wz, double m_ab, double& hx,
                             double& hy, double& hz, double* n0, bool rotate, bool update) {
  // Contact-point relative velocity v_ab = vr + W x n.
  const double vax = vrx + (Wy * nz - Wz * ny);
  const double vay = vry + (Wz * nx - Wx * nz);
  const double vaz = vrz + (Wx * ny - Wy * nx);
  const double vn = vax * nx + vay * ny + vaz * nz;
  const double vtx = vax - vn * nx, vty = vay - vn * ny, vtz = vaz - vn * nz;
  ContactResult out;
  double ftx, fty, ftz, fn;
  if (K.thesis) {
    const double eta_n = K.cn * std::sqrt(m_ab * K.kn);
    fn = -(K.kn * overlap + eta_n * vn);  // component of F_n along n_ab (negative = repulsive)
    if (K.limit && fn > 0.0) fn = 0.0;
    const double fn_mag = std::abs(fn);  // |F_ab,n| of eq. 2.22 (the attractive end-of-contact force included)
    double dx = hx, dy = hy, dz = hz;
    if (rotate && (n0[0] != 0.0 || n0[1] != 0.0 || n0[2] != 0.0)) {
      // Rodrigues rotation taking n0 into n: d' = c d + k x d + (k.d) k / (1 + c), k = n0 x n.
      const double kx = n0[1] * nz - n0[2] * ny, ky = n0[2] * nx - n0[0] * nz, kz = n0[0] * ny - n0[1] * nx;
      const double c = n0[0] * nx + n0[1] * ny + n0[2] * nz;
      if (c > -0.5) {
        const double kd = (kx * dx + ky * dy + kz * dz) / (1.0 + c);
        const double rx = c * dx + (ky * dz - kz * dy) + kd * kx;
        const double ry = c * dy + (kz * dx - kx * dz) + kd * ky;
        const double rz = c * dz + (kx * dy - ky * dx) + kd * kz;
        dx = rx, dy = ry, dz = rz;
      }
    }
    dx += vtx * K.dt, dy += vty * K.dt, dz += vtz * K.dt;
    const double eta_t = K.ct * std::sqrt(kTwoSevenths * m_ab * K.kt);
    ftx = -K.kt * dx - eta_t * vtx;
    fty = -K.kt * dy - eta_t * vty;
    ftz = -K.kt * dz - eta_t * vtz;
    const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
    const double lim = K.mu * fn_mag;
    if (ft2 > lim * lim) {
      const double s = lim / std::sqrt(ft2);
      ftx *= s, fty *= s, ftz *= s;
      dx = -ftx / K.kt, dy = -fty / K.kt, dz = -ftz / K.kt;  // eq. 2.25, second line
    }
    if (update) {
      hx = dx, hy = dy, hz = dz;
      if (rotate) n0[0] = nx, n0[1] = ny, n0[2] = nz;
    }
  } else {
    fn = -(K.kn * overlap + m_ab * K.gn * vn);
    if (K.limit && fn > 0.0) fn = 0.0;
    double sx = hx, sy = hy, sz = hz;
    if (update) {
      sx += vtx * K.dt, sy += vty * K.dt, sz += vtz * K.dt;
    }
    const double shrmag2 = sx * sx + sy * sy + sz * sz;
    if (update) {
      const double sn = sx * nx + sy * ny + sz * nz;
      sx -= sn * nx, sy -= sn * ny, sz -= sn * nz;
    }
    const double damp = m_ab * K.gt;
    ftx = -(K.kt * sx + damp * vtx);
    fty = -(K.kt * sy + damp * vty);
    ftz = -(K.kt * sz + damp * vtz);
    const double fs = std::sqrt(ftx * ftx + fty * fty + ftz * ftz);
    const double lim = K.mu * std::abs(fn);
    if (fs > lim) {
      if (shrmag2 != 0.0) {
        const double r = lim / fs, a = damp / K.kt;
        sx = r * (sx + a * vtx) - a * vtx;
        sy = r * (sy + a * vty) - a * vty;
        sz = r * (sz + a * vtz) - a * vtz;
        ftx *= r, fty *= r, ftz *= r;
      } else {
        ftx = fty = ftz = 0.0;
      }
    }
    if (update) hx = sx, hy = sy, hz = sz;
  }
  out.fx = fn * nx + ftx;
  out.fy = fn * ny + fty;
  out.fz = fn * nz + ftz;
  out.cx = ny * ftz - nz * fty;
  out.cy = nz * ftx - nx * ftz;
  out.cz = nx * fty - ny * ftx;
  return out;
}

ContactKernel make_kernel(const DemOptions& o, const ContactDerived& d) {
  ContactKernel K;
  K.thesis = o.contact.model == ContactModel::kThesis;
  K.limit = o.contact.limit_normal_force;
  K.kn = o.contact.kn_n_m;
  K.kt = d.kt_n_m;
  K.mu = o.contact.mu;
  K.dt = o.dt_s;
  K.cn = d.eta_n_factor;
  K.ct = d.eta_t_factor;
  K.gn = o.contact.gamma_n_1_s;
  K.gt = d.gamma_t_1_s;
  return K;
}

}  // namespace

void ParticleStore::add_sphere(double px, double py, double pz, double d_m, double rho_kg_m3, double pvx,
                               double pvy, double pvz, std::int64_t label) {
  x.push_back(px), y.push_back(py), z.push_back(pz);
  vx.push_back(pvx), vy.push_back(pvy), vz.push_back(pvz);
  wx.push_back(0), wy.push_back(0), wz.push_back(0);
  radius.push_back(0.5 * d_m);
  mass.push_back(rho_kg_m3 * kPi / 6.0 * d_m * d_m * d_m);
  fx.push_back(0), fy.push_back(0), fz.push_back(0);
  tx.push_back(0), ty.push_back(0), tz.push_back(0);
  id.push_back(label >= 0 ? label : static_cast<std::int64_t>(id.size()));
}

ContactDerived derive_contact(const ContactOptions& c) {
  ContactDerived d;
  if (c.model == ContactModel::kThesis) {
    const double ln_en = std::log(c.en), ln_et = std::log(c.et);
    d.kt_n_m = kTwoSevenths * c.kn_n_m * (kPi * kPi + ln_et * ln_et) / (kPi * kPi + ln_en * ln_en);
    d.eta_n_factor = damping_factor(c.en);
    d.eta_t_factor = damping_factor(c.et);
  } else {
    d.kt_n_m = c.kt_n_m > 0.0 ? c.kt_n_m : kTwoSevenths * c.kn_n_m;
    d.gamma_t_1_s = c.gamma_t_1_s >= 0.0 ? c.gamma_t_1_s : 0.5 * c.gamma_n_1_s;
  }
  return d;
}

double contact_time(const ContactOptions& c, double m_ab_kg) {
  const ContactDerived d = derive_contact(c);
  const double eta = c.model == ContactModel::kThesis ? d.eta_n_factor * std::sqrt(m_ab_kg * c.kn_n_m)
                                                      : m_ab_kg * c.gamma_n_1_s;
  const double w2 = c.kn_n_m / m_ab_kg - std::pow(eta / (2.0 * m_ab_kg), 2);
  require(w2 > 0.0, "contact", "gamma_n_1_s", c.gamma_n_1_s,
          "an underdamped contact (gamma_n^2 / 4 < kn / m_ab for every pair and wall contact)");
  return kPi / std::sqrt(w2);
}

void DemOptions::add_box_walls() {
  for (int a = 0; a < 3; ++a) {
    if (periodic[a]) continue;  // no walls across a periodic axis
    PlaneWall lo, hi;
    lo.point = box_lo_m;
    lo.normal = {0, 0, 0};
    lo.normal[a] = 1.0;
    hi.point = box_hi_m;
    hi.normal = {0, 0, 0};
    hi.normal[a] = -1.0;
    planes.push_back(lo);
    planes.push_back(hi);
  }
}

void DemOptions::validate() const {
  const std::string w = "dem options";
  const ContactOptions& c = contact;
  require(std::isfinite(c.kn_n_m) && c.kn_n_m > 0.0, w, "contact.kn_n_m", c.kn_n_m, "finite and > 0");
  require(std::isfinite(c.mu) && c.mu >= 0.0, w, "contact.mu", c.mu, "finite and >= 0");
  if (c.model == ContactModel::kThesis) {
    require(std::isfinite(c.en) && c.en > 0.0 && c.en <= 1.0, w, "contact.en", c.en, "0 < en <= 1");
    require(std::isfinite(c.et) && c.et > 0.0 && c.et <= 1.0, w, "contact.et", c.et, "0 < et <= 1");
  } else {
    require(std::isfinite(c.kt_n_m), w, "contact.kt_n_m", c.kt_n_m, "finite (<= 0 selects 2/7 kn)");
    require(std::isfinite(c.gamma_n_1_s) && c.gamma_n_1_s >= 0.0, w, "contact.gamma_n_1_s", c.gamma_n_1_s,
            "finite and >= 0");
    require(std::isfinite(c.gamma_t_1_s), w, "contact.gamma_t_1_s", c.gamma_t_1_s,
            "finite (< 0 selects gamma_n / 2)");
  }
  require(std::isfinite(dt_s) && dt_s > 0.0, w, "dt_s", dt_s, "finite and > 0");
  require(std::isfinite(skin_m) && skin_m >= 0.0, w, "skin_m", skin_m, "finite and >= 0");
  require(finite3(gravity_m_s2), w, "gravity_m_s2[z]", gravity_m_s2[2], "all components finite");
  for (int a = 0; a < 3; ++a) {
    const std::string ax = std::string(1, "xyz"[a]);
    require(std::isfinite(box_lo_m[a]) && std::isfinite(box_hi_m[a]) && box_hi_m[a] > box_lo_m[a], w,
            "box_hi_m[" + ax + "]", box_hi_m[a], "finite and > box_lo_m[" + ax + "]");
  }
  for (std::size_t k = 0; k < planes.size(); ++k) {
    const auto& n = planes[k].normal;
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    require(finite3(planes[k].point) && finite3(n) && len > 0.0, w, "planes[" + std::to_string(k) + "].normal",
            len, "finite point and normal of non-zero length");
    for (int a = 0; a < 3; ++a)
      require(!periodic[a] || n[a] == 0.0, w, "planes[" + std::to_string(k) + "].normal[" + "xyz"[a] + "]", n[a],
              std::string("0: axis ") + "xyz"[a] + " is periodic (walls across a periodic axis are refused)");
  }
  if (cylinder) {
    for (int a = 0; a < 2; ++a)
      require(!periodic[a], w, "cylinder", cylinder->radius_m,
              std::string("absent: axis ") + "xyz"[a] + " is periodic and the cylinder would cross it");
  }
  if (cylinder)
    require(std::isfinite(cylinder->cx_m) && std::isfinite(cylinder->cy_m) && std::isfinite(cylinder->radius_m) &&
                cylinder->radius_m > 0.0,
            w, "cylinder.radius_m", cylinder->radius_m, "finite centre and radius > 0");
  require(planes.size() + (cylinder ? 1 : 0) <= 32, w, "planes.size()", planes.size(),
          "at most 32 walls (planes + cylinder)");
  require(threads >= 0, w, "threads", threads, ">= 0 (0 = OpenMP default)");
  require(std::isfinite(max_dt_over_contact_time) && max_dt_over_contact_time > 0.0, w,
          "max_dt_over_contact_time", max_dt_over_contact_time, "finite and > 0");
  require(std::isfinite(initial_overlap_tolerance) && initial_overlap_tolerance >= 0.0, w,
          "initial_overlap_tolerance", initial_overlap_tolerance, "finite and >= 0");
}

void DemOptions::validate(const ParticleStore& p) const {
  validate();
  const std::string w = "dem particles";
  const std::size_t n = p.size();
  require(n > 0, w, "particle count", n, "> 0");
  for (const auto* v : {&p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.radius, &p.mass})
    require(v->size() == n, w, "array size", v->size(), "equal to x.size() = " + std::to_string(n));
  double r_min = 1e300, r_max = 0, m_min = 1e300;
  for (std::size_t i = 0; i < n; ++i) {
    // The label is only built for the message (building it for every particle is slow).
    auto check = [&](bool ok, const std::string& field, double value, const std::string& constraint) {
      if (!ok) require(false, w, particle_label(p, i) + " " + field, value, constraint);
    };
    const double pos[3] = {p.x[i], p.y[i], p.z[i]};
    for (int a = 0; a < 3; ++a) {
      const std::string ax = std::string(1, "xyz"[a]);
      check(std::isfinite(pos[a]), ax, pos[a], "finite");
      if (!(pos[a] >= box_lo_m[a] && (periodic[a] ? pos[a] < box_hi_m[a] : pos[a] <= box_hi_m[a])))
        check(false, ax, pos[a],
              "inside the box [" + detail::to_text(box_lo_m[a]) + ", " + detail::to_text(box_hi_m[a]) +
                  (periodic[a] ? ") m (periodic axis)" : "] m"));
    }
    for (const auto& [v, name] : {std::pair{p.vx[i], "vx"}, {p.vy[i], "vy"}, {p.vz[i], "vz"}, {p.wx[i], "wx"},
                                  {p.wy[i], "wy"}, {p.wz[i], "wz"}})
      check(std::isfinite(v), name, v, "finite");
    check(std::isfinite(p.radius[i]) && p.radius[i] > 0.0, "radius", p.radius[i], "finite and > 0");
    check(std::isfinite(p.mass[i]) && p.mass[i] > 0.0, "mass", p.mass[i], "finite and > 0");
    r_min = std::min(r_min, p.radius[i]);
    r_max = std::max(r_max, p.radius[i]);
    m_min = std::min(m_min, p.mass[i]);
    for (std::size_t k = 0; k < planes.size(); ++k) {
      const auto& pl = planes[k];
      const double len = std::sqrt(pl.normal[0] * pl.normal[0] + pl.normal[1] * pl.normal[1] +
                                   pl.normal[2] * pl.normal[2]);
      const double dist = ((p.x[i] - pl.point[0]) * pl.normal[0] + (p.y[i] - pl.point[1]) * pl.normal[1] +
                           (p.z[i] - pl.point[2]) * pl.normal[2]) /
                          len;
      if (!(dist >= p.radius[i] * (1.0 - 2.0 * initial_overlap_tolerance)))
        check(false, "distance to planes[" + std::to_string(k) + "]", dist,
              ">= radius " + detail::to_text(p.radius[i]) + " m (no initial wall overlap)");
    }
    if (cylinder) {
      const double gap = cylinder->radius_m - std::hypot(p.x[i] - cylinder->cx_m, p.y[i] - cylinder->cy_m);
      if (!(gap >= p.radius[i] * (1.0 - 2.0 * initial_overlap_tolerance)))
        check(false, "gap to the cylinder", gap,
              ">= radius " + detail::to_text(p.radius[i]) + " m (inside, no initial wall overlap)");
    }
  }
  // dt against the shortest contact time (lightest pair and lightest particle on a wall).
  const double tc = std::min(contact_time(contact, 0.5 * m_min), contact_time(contact, m_min));
  require(dt_s <= max_dt_over_contact_time * tc, w, "dt_s", dt_s,
          "dt_s <= max_dt_over_contact_time * t_c = " + detail::to_text(max_dt_over_contact_time) + " * " +
              detail::to_text(tc) + " s");
  (void)r_min;
  // One image at most within reach on a periodic axis: the list cutoff 2 R_max + skin must not
  // exceed half the period.
  for (int a = 0; a < 3; ++a) {
    if (!periodic[a]) continue;
    const std::string ax = std::string(1, "xyz"[a]);
    const double need = 2.0 * (2.0 * r_max + skin_m);
    require(box_hi_m[a] - box_lo_m[a] >= need, w, "box_hi_m[" + ax + "] - box_lo_m[" + ax + "] (periodic[" + ax + "])",
            box_hi_m[a] - box_lo_m[a],
            ">= 2 (2 R_max + skin_m) = " + detail::to_text(need) + " m on a periodic axis");
  }
  // Initial overlaps: bin with cells >= the largest diameter.
  std::array<int, 3> nc{};
  std::array<double, 3> width{};
  for (int a = 0; a < 3; ++a) {
    const double len = box_hi_m[a] - box_lo_m[a];
    nc[a] = std::max(1, std::min(1024, static_cast<int>(len / (2.0 * r_max))));
    width[a] = len / nc[a];
  }
  auto cell_of = [&](std::size_t i, int a) {
    const double pos = a == 0 ? p.x[i] : a == 1 ? p.y[i] : p.z[i];
    return std::clamp(static_cast<int>((pos - box_lo_m[a]) / width[a]), 0, nc[a] - 1);
  };
  const std::size_t ncells = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
  std::vector<std::int64_t> start(ncells + 1, 0);
  std::vector<std::size_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell[i] = (static_cast<std::size_t>(cell_of(i, 2)) * nc[1] + cell_of(i, 1)) * nc[0] + cell_of(i, 0);
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) start[c + 1] += start[c];
  std::vector<std::size_t> members(n);
  {
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members[fill[cell[i]]++] = i;
  }
  const double len[3] = {box_hi_m[0] - box_lo_m[0], box_hi_m[1] - box_lo_m[1], box_hi_m[2] - box_lo_m[2]};
  for (std::size_t i = 0; i < n; ++i) {
    int cxs[3], cys[3], czs[3];
    const int ncx = neighbour_cells(cell_of(i, 0), nc[0], periodic[0], cxs);
    const int ncy = neighbour_cells(cell_of(i, 1), nc[1], periodic[1], cys);
    const int ncz = neighbour_cells(cell_of(i, 2), nc[2], periodic[2], czs);
    for (int kz = 0; kz < ncz; ++kz)
      for (int ky = 0; ky < ncy; ++ky)
        for (int kx = 0; kx < ncx; ++kx) {
          const std::size_t c = (static_cast<std::size_t>(czs[kz]) * nc[1] + cys[ky]) * nc[0] + cxs[kx];
          for (std::int64_t m = start[c]; m < start[c + 1]; ++m) {
            const std::size_t j = members[m];
            if (j <= i) continue;
            const double rx = min_image(p.x[j] - p.x[i], len[0], periodic[0]);
            const double ry = min_image(p.y[j] - p.y[i], len[1], periodic[1]);
            const double rz = min_image(p.z[j] - p.z[i], len[2], periodic[2]);
            const double dist = std::sqrt(rx * rx + ry * ry + rz * rz);
            const double overlap = p.radius[i] + p.radius[j] - dist;
            const double allowed = initial_overlap_tolerance * 2.0 * std::min(p.radius[i], p.radius[j]);
            if (!(overlap <= allowed))
              require(false, w, "overlap of " + particle_label(p, i) + " and " + particle_label(p, j),
                    overlap,
                    "<= initial_overlap_tolerance * smaller diameter = " + detail::to_text(allowed) + " m");
          }
        }
  }
}

DemSystem::DemSystem(DemOptions options, ParticleStore particles)
    : options_(std::move(options)), p_(std::move(particles)) {
  const std::size_t n = p_.size();
  if (p_.id.size() != n) {
    p_.id.resize(n);
    for (std::size_t i = 0; i < n; ++i) p_.id[i] = static_cast<std::int64_t>(i);
  }
  options_.validate(p_);
  require(n < static_cast<std::size_t>(INT32_MAX), "dem particles", "particle count", n, "< 2^31");
  for (auto* v : {&p_.fx, &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz}) v->assign(n, 0.0);
  derived_ = derive_contact(options_.contact);
  setup_particles();
  for (const auto& pl : options_.planes) {
    const double len = std::sqrt(pl.normal[0] * pl.normal[0] + pl.normal[1] * pl.normal[1] + pl.normal[2] * pl.normal[2]);
    plane_normals_.push_back({pl.normal[0] / len, pl.normal[1] / len, pl.normal[2] / len});
  }
  wall_hist_.assign(options_.planes.size() + (options_.cylinder ? 1 : 0), std::vector<double>(3 * n, 0.0));
  if (options_.cylinder) cyl_n0_.assign(3 * n, 0.0);
  wall_touch_.assign(n, 0u);
  external_.fx.assign(n, 0.0);
  external_.fy.assign(n, 0.0);
  external_.fz.assign(n, 0.0);
  parallel_ = n >= 512;
  row_start_.assign(n + 1, 0);
  col_start_.assign(n + 1, 0);
  build_list();
}

void DemSystem::setup_particles() {
  const std::size_t n = p_.size();
  inv_mass_.resize(n);
  inv_inertia_.resize(n);
  double r_max = 0;
  for (std::size_t i = 0; i < n; ++i) {
    inv_mass_[i] = 1.0 / p_.mass[i];
    inv_inertia_[i] = 1.0 / (0.4 * p_.mass[i] * p_.radius[i] * p_.radius[i]);
    r_max = std::max(r_max, p_.radius[i]);
  }
  const double cmin = 2.0 * r_max + options_.skin_m;
  for (int a = 0; a < 3; ++a) {
    const double len = options_.box_hi_m[a] - options_.box_lo_m[a];
    box_len_[a] = len;
    ncell_[a] = std::max(1, std::min(4096, static_cast<int>(len / cmin)));
    cell_width_[a] = len / ncell_[a];
  }
}

int DemSystem::threads() const { return options_.threads > 0 ? options_.threads : omp_get_max_threads(); }

inline double DemSystem::wrap_and_displacement2(std::size_t i) {
  const auto& per = options_.periodic;
  const auto& lo = options_.box_lo_m;
  const auto& hi = options_.box_hi_m;
  if (per[0]) p_.x[i] = wrap_into(p_.x[i], lo[0], hi[0], box_len_[0]);
  if (per[1]) p_.y[i] = wrap_into(p_.y[i], lo[1], hi[1], box_len_[1]);
  if (per[2]) p_.z[i] = wrap_into(p_.z[i], lo[2], hi[2], box_len_[2]);
  const double dx = min_image(p_.x[i] - x_build_[i], box_len_[0], per[0]);
  const double dy = min_image(p_.y[i] - y_build_[i], box_len_[1], per[1]);
  const double dz = min_image(p_.z[i] - z_build_[i], box_len_[2], per[2]);
  return dx * dx + dy * dy + dz * dz;
}

void DemSystem::separation(std::size_t i, std::size_t j, double& rx, double& ry, double& rz) const {
  const auto& per = options_.periodic;
  rx = min_image(p_.x[j] - p_.x[i], box_len_[0], per[0]);
  ry = min_image(p_.y[j] - p_.y[i], box_len_[1], per[1]);
  rz = min_image(p_.z[j] - p_.z[i], box_len_[2], per[2]);
}

void DemSystem::build_list() {
  const std::size_t n = p_.size();
  const auto& lo = options_.box_lo_m;
  const auto& hi = options_.box_hi_m;
  const double skin = options_.skin_m;
  // Bin (serial counting sort: members of a cell in index order).
  const std::size_t ncells = static_cast<std::size_t>(ncell_[0]) * ncell_[1] * ncell_[2];
  std::vector<std::int32_t> cell(n);
  std::vector<std::int64_t> start(ncells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double pos[3] = {p_.x[i], p_.y[i], p_.z[i]};
    int c[3];
    for (int a = 0; a < 3; ++a) {
      if (!(pos[a] >= lo[a] && pos[a] <= hi[a])) {
        std::ostringstream os;
        os << "dem: " << particle_label(p_, i) << " left the neighbour-search box at t = " << time_s_ << " s (step "
           << steps_ << "): " << "xyz"[a] << " = " << pos[a] << " m outside [" << lo[a] << ", " << hi[a]
           << "]; check walls, dt_s and the forces";
        throw Error(os.str());
      }
      c[a] = std::min(static_cast<int>((pos[a] - lo[a]) / cell_width_[a]), ncell_[a] - 1);
    }
    cell[i] = static_cast<std::int32_t>((static_cast<std::size_t>(c[2]) * ncell_[1] + c[1]) * ncell_[0] + c[0]);
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) start[c + 1] += start[c];
  std::vector<std::int32_t> members(n);
  {
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members[fill[cell[i]]++] = static_cast<std::int32_t>(i);
  }
  const int nx = ncell_[0], ny = ncell_[1], nz = ncell_[2];
  // Visits the candidates j > i of particle i within R_i + R_j + skin, in cell order.
  const auto& per = options_.periodic;
  auto visit = [&](std::size_t i, auto&& emit) {
    const int c = cell[i];
    int xs[3], ys[3], zs[3];
    const int ncx = neighbour_cells(c % nx, nx, per[0], xs);
    const int ncy = neighbour_cells((c / nx) % ny, ny, per[1], ys);
    const int ncz = neighbour_cells(c / (nx * ny), nz, per[2], zs);
    const double xi = p_.x[i], yi = p_.y[i], zi = p_.z[i], ri = p_.radius[i];
    for (int kz = 0; kz < ncz; ++kz) {
      const int z = zs[kz];
      for (int ky = 0; ky < ncy; ++ky) {
        const int y = ys[ky];
        for (int kx = 0; kx < ncx; ++kx) {
          const int x = xs[kx];
          const std::size_t cc = (static_cast<std::size_t>(z) * ny + y) * nx + x;
          for (std::int64_t m = start[cc]; m < start[cc + 1]; ++m) {
            const std::int32_t j = members[m];
            if (static_cast<std::size_t>(j) <= i) continue;
            const double rx = min_image(p_.x[j] - xi, box_len_[0], per[0]);
            const double ry = min_image(p_.y[j] - yi, box_len_[1], per[1]);
            const double rz = min_image(p_.z[j] - zi, box_len_[2], per[2]);
            const double cut = ri + p_.radius[j] + skin;
            if (rx * rx + ry * ry + rz * rz < cut * cut) emit(j);
          }
        }
      }
    }
  };
  std::vector<std::int64_t> new_start(n + 1, 0);
#pragma omp parallel for schedule(static) num_threads(threads()) if (parallel_)
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t count = 0;
    visit(i, [&](std::int32_t) { ++count; });
    new_start[i + 1] = count;
  }
  for (std::size_t i = 0; i < n; ++i) new_start[i + 1] += new_start[i];
  const std::size_t m = static_cast<std::size_t>(new_start[n]);
  std::vector<std::int32_t> new_i(m), new_j(m);
  std::vector<double> hx(m), hy(m), hz(m), nx0(m), ny0(m), nz0(m), ov(m);
  std::vector<std::uint8_t> pt(m), ph(m);
#pragma omp parallel for schedule(static) num_threads(threads()) if (parallel_)
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t k = new_start[i];
    visit(i, [&](std::int32_t j) { new_j[k++] = j; });
    std::sort(new_j.begin() + new_start[i], new_j.begin() + new_start[i + 1]);
    // Carry the history over: the old row i is sorted by j too.
    const auto old_begin = pair_j_.begin() + row_start_[i], old_end = pair_j_.begin() + row_start_[i + 1];
    for (std::int64_t q = new_start[i]; q < new_start[i + 1]; ++q) {
      new_i[q] = static_cast<std::int32_t>(i);
      const auto it = std::lower_bound(old_begin, old_end, new_j[q]);
      if (it != old_end && *it == new_j[q]) {
        const std::size_t o = static_cast<std::size_t>(it - pair_j_.begin());
        hx[q] = hist_x_[o], hy[q] = hist_y_[o], hz[q] = hist_z_[o];
        nx0[q] = n0_x_[o], ny0[q] = n0_y_[o], nz0[q] = n0_z_[o];
        ov[q] = pair_overlap_[o];
        pt[q] = ptouch_[o], ph[q] = phist_[o];
      } else {
        hx[q] = hy[q] = hz[q] = nx0[q] = ny0[q] = nz0[q] = ov[q] = 0.0;
        pt[q] = ph[q] = 0;
      }
    }
  }
  row_start_.swap(new_start);
  pair_i_.swap(new_i);
  pair_j_.swap(new_j);
  hist_x_.swap(hx), hist_y_.swap(hy), hist_z_.swap(hz);
  n0_x_.swap(nx0), n0_y_.swap(ny0), n0_z_.swap(nz0);
  pair_overlap_.swap(ov);
  ptouch_.swap(pt), phist_.swap(ph);
  // Transpose (pairs by their second particle, ascending pair index).
  col_start_.assign(n + 1, 0);
  for (std::size_t k = 0; k < m; ++k) ++col_start_[pair_j_[k] + 1];
  for (std::size_t i = 0; i < n; ++i) col_start_[i + 1] += col_start_[i];
  col_slot_.resize(m);
  ctouch_.assign(m, 0);
  {
    std::vector<std::int64_t> fill(col_start_.begin(), col_start_.end() - 1);
    for (std::size_t k = 0; k < m; ++k) {
      col_slot_[k] = fill[pair_j_[k]]++;
      ctouch_[static_cast<std::size_t>(col_slot_[k])] = ptouch_[k];
    }
  }
  crec_.assign(kPairStride * m, 0.0);
  row_sum_.resize(6 * n);
  x_build_ = p_.x;
  y_build_ = p_.y;
  z_build_ = p_.z;
  rebuild_pending_ = false;
  ++rebuilds_;
}

void DemSystem::pair_forces(bool update_history) {
  const ContactKernel K = make_kernel(options_, derived_);
  const std::size_t n = p_.size();
  const std::size_t m = pair_j_.size();
  const double* x = p_.x.data();
  const double* y = p_.y.data();
  const double* z = p_.z.data();
  const double* rad = p_.radius.data();
  const bool px = options_.periodic[0], py = options_.periodic[1], pz = options_.periodic[2];
  const double lx = box_len_[0], ly = box_len_[1], lz = box_len_[2];
  long events = 0;
  double mo = 0.0;
  // Rows (particles i) in contiguous blocks of about equal pair counts, one per thread. Each row
  // is summed in its own order whatever the split, so the split changes no bit.
#pragma omp parallel reduction(+ : events) reduction(max : mo) num_threads(threads()) if (parallel_)
  {
    const std::size_t nt = static_cast<std::size_t>(omp_get_num_threads()), t = static_cast<std::size_t>(omp_get_thread_num());
    auto split = [&](std::size_t q) -> std::size_t {
      if (q >= nt) return n;
      const std::int64_t target = static_cast<std::int64_t>(m * q / nt);
      return static_cast<std::size_t>(std::lower_bound(row_start_.begin(), row_start_.end() - 1, target) -
                                      row_start_.begin());
    };
    const std::size_t i0 = split(t), i1 = split(t + 1);
    for (std::size_t i = i0; i < i1; ++i) {
      // The row sum of particle i (partners j > i in ascending j), in the order the gather used
      // to add the pair records.
      double sx = 0, sy = 0, sz = 0, cx = 0, cy = 0, cz = 0;
      const double xi = x[i], yi = y[i], zi = z[i], ri = rad[i];
      const std::int64_t k1 = row_start_[i + 1];
      for (std::int64_t kk = row_start_[i]; kk < k1; ++kk) {
        const std::size_t k = static_cast<std::size_t>(kk);
        const std::size_t j = static_cast<std::size_t>(pair_j_[k]);
        const double rx = min_image(x[j] - xi, lx, px), ry = min_image(y[j] - yi, ly, py),
                     rz = min_image(z[j] - zi, lz, pz);
        const double rsq = rx * rx + ry * ry + rz * rz;
        const double rj = rad[j];
        const double radsum = ri + rj;
        if (rsq >= radsum * radsum) {
          // Apart: an exact zero contribution (both sums skip it) and no history.
          if (ptouch_[k]) {
            ptouch_[k] = 0;
            ctouch_[static_cast<std::size_t>(col_slot_[k])] = 0;
            pair_overlap_[k] = 0.0;
          }
          if (update_history && phist_[k]) {
            hist_x_[k] = hist_y_[k] = hist_z_[k] = 0.0;
            if (K.thesis) n0_x_[k] = n0_y_[k] = n0_z_[k] = 0.0;  // the previous normal is thesis-only
            phist_[k] = 0;
          }
          continue;
        }
        const double r = std::sqrt(rsq);
        const double inv_r = 1.0 / r;
        const double nx = rx * inv_r, ny = ry * inv_r, nz = rz * inv_r;
        const double mi = p_.mass[i], mj = p_.mass[j];
        const double m_ab = mi * mj / (mi + mj);
        double n0[3] = {0.0, 0.0, 0.0};
        if (K.thesis) n0[0] = n0_x_[k], n0[1] = n0_y_[k], n0[2] = n0_z_[k];
        const ContactResult c =
            contact(K, nx, ny, nz, radsum - r, p_.vx[i] - p_.vx[j], p_.vy[i] - p_.vy[j], p_.vz[i] - p_.vz[j],
                    ri * p_.wx[i] + rj * p_.wx[j], ri * p_.wy[i] + rj * p_.wy[j], ri * p_.wz[i] + rj * p_.wz[j],
                    m_ab, hist_x_[k], hist_y_[k], hist_z_[k], n0, K.thesis, update_history);
        if (update_history && K.thesis) n0_x_[k] = n0[0], n0_y_[k] = n0[1], n0_z_[k] = n0[2];
        sx += c.fx, sy += c.fy, sz += c.fz;
        cx += c.cx, cy += c.cy, cz += c.cz;
        // The record for j's gather, at j's position in the transpose (read there in order).
        const std::size_t q = static_cast<std::size_t>(col_slot_[k]);
        double* out = &crec_[kPairStride * q];
        out[0] = c.fx, out[1] = c.fy, out[2] = c.fz;
        out[3] = c.cx, out[4] = c.cy, out[5] = c.cz;
        ctouch_[q] = 1;
        ptouch_[k] = 1;
        if (update_history) phist_[k] = 1;
        if (update_history && pair_overlap_[k] == 0.0) ++events;
        pair_overlap_[k] = radsum - r;
        mo = std::max(mo, radsum - r);
      }
      double* rs = &row_sum_[6 * i];
      rs[0] = sx, rs[1] = sy, rs[2] = sz, rs[3] = cx, rs[4] = cy, rs[5] = cz;
    }
  }
  contact_events_ += events;
  step_max_overlap_ = mo;
}

// Total force and torque on particle i: pairs (fixed order), walls, gravity, external force.
void DemSystem::gather_particle(const ContactKernel& K, std::size_t i, bool update_history, double& fx, double& fy,
                                double& fz, double& tx, double& ty, double& tz, double& wall_overlap_out) {
  // Partners above i (summed by the pair pass), then partners below i in ascending order.
  // Touching pairs only: skipping an apart pair is adding an exact zero.
  const double* rs = &row_sum_[6 * i];
  double sx = rs[0], sy = rs[1], sz = rs[2], cx = rs[3], cy = rs[4], cz = rs[5];
  const std::uint8_t* touching = ctouch_.data();
  for (std::int64_t q = col_start_[i]; q < col_start_[i + 1]; ++q) {
    if (!touching[q]) continue;
    const double* o = &crec_[kPairStride * static_cast<std::size_t>(q)];
    sx -= o[0], sy -= o[1], sz -= o[2];
    cx += o[3], cy += o[4], cz += o[5];
  }
  const double ri = p_.radius[i], mi = p_.mass[i];
  const double xi = p_.x[i], yi = p_.y[i], zi = p_.z[i];
  const double wxr = ri * p_.wx[i], wyr = ri * p_.wy[i], wzr = ri * p_.wz[i];
  double wall_overlap = 0.0;
  std::uint32_t mask = wall_touch_[i];
  for (std::size_t w = 0; w < plane_normals_.size(); ++w) {
    const auto& N = plane_normals_[w];
    const auto& P = options_.planes[w].point;
    const double dist = (xi - P[0]) * N[0] + (yi - P[1]) * N[1] + (zi - P[2]) * N[2];
    const std::uint32_t bit = 1u << w;
    if (dist >= ri) {
      // The touch mask avoids reading (and rewriting) every wall history every step.
      if (update_history && (mask & bit)) {
        double* h = &wall_hist_[w][3 * i];
        h[0] = h[1] = h[2] = 0.0;
        mask &= ~bit;
      }
      continue;
    }
    double* h = &wall_hist_[w][3 * i];
    if (update_history) mask |= bit;
    const ContactResult c = contact(K, -N[0], -N[1], -N[2], ri - dist, p_.vx[i], p_.vy[i], p_.vz[i], wxr, wyr, wzr,
                                    mi, h[0], h[1], h[2], nullptr, false, update_history);
    wall_overlap = std::max(wall_overlap, ri - dist);
    sx += c.fx, sy += c.fy, sz += c.fz;
    cx += c.cx, cy += c.cy, cz += c.cz;
  }
  if (options_.cylinder) {
    const auto& C = *options_.cylinder;
    const double ex = xi - C.cx_m, ey = yi - C.cy_m;
    const double rho = std::sqrt(ex * ex + ey * ey);
    const double gap = C.radius_m - rho;
    double* h = &wall_hist_.back()[3 * i];
    double* n0 = &cyl_n0_[3 * i];
    const std::uint32_t bit = 1u << plane_normals_.size();
    if (gap >= ri || rho == 0.0) {
      if (update_history && (mask & bit)) {
        h[0] = h[1] = h[2] = n0[0] = n0[1] = n0[2] = 0.0;
        mask &= ~bit;
      }
    } else {
      if (update_history) mask |= bit;
      const ContactResult c = contact(K, ex / rho, ey / rho, 0.0, ri - gap, p_.vx[i], p_.vy[i], p_.vz[i], wxr, wyr,
                                      wzr, mi, h[0], h[1], h[2], n0, true, update_history);
      wall_overlap = std::max(wall_overlap, ri - gap);
      sx += c.fx, sy += c.fy, sz += c.fz;
      cx += c.cx, cy += c.cy, cz += c.cz;
    }
  }
  wall_overlap_out = wall_overlap;
  wall_touch_[i] = mask;
  const auto& g = options_.gravity_m_s2;
  fx = sx + mi * g[0] + external_.fx[i];
  fy = sy + mi * g[1] + external_.fy[i];
  fz = sz + mi * g[2] + external_.fz[i];
  tx = ri * cx, ty = ri * cy, tz = ri * cz;
}

void DemSystem::evaluate_forces(bool update_history) {
  if (hook_) hook_(time_s_, p_, external_);
  pair_forces(update_history);
  const std::size_t n = p_.size();
  const ContactKernel K = make_kernel(options_, derived_);
  double mo = 0.0;
#pragma omp parallel for schedule(static) reduction(max : mo) num_threads(threads()) if (parallel_)
  for (std::size_t i = 0; i < n; ++i) {
    double w;
    gather_particle(K, i, update_history, p_.fx[i], p_.fy[i], p_.fz[i], p_.tx[i], p_.ty[i], p_.tz[i], w);
    mo = std::max(mo, w);
  }
  step_max_wall_overlap_ = mo;
  forces_valid_ = true;
}

void DemSystem::step_euler() {
  if (rebuild_pending_) build_list();
  if (hook_) hook_(time_s_, p_, external_);
  pair_forces(true);
  const std::size_t n = p_.size();
  const double dt = options_.dt_s;
  const ContactKernel K = make_kernel(options_, derived_);
  const double limit = 0.25 * options_.skin_m * options_.skin_m;
  double mo = 0.0;
  int moved = 0;
#pragma omp parallel for schedule(static) reduction(max : mo, moved) num_threads(threads()) if (parallel_)
  for (std::size_t i = 0; i < n; ++i) {
    double fx, fy, fz, tx, ty, tz, w;
    gather_particle(K, i, true, fx, fy, fz, tx, ty, tz, w);
    mo = std::max(mo, w);
    p_.fx[i] = fx, p_.fy[i] = fy, p_.fz[i] = fz, p_.tx[i] = tx, p_.ty[i] = ty, p_.tz[i] = tz;
    const double im = inv_mass_[i], ii = inv_inertia_[i];
    p_.vx[i] += dt * fx * im, p_.vy[i] += dt * fy * im, p_.vz[i] += dt * fz * im;   // eq. 2.27
    p_.x[i] += dt * p_.vx[i], p_.y[i] += dt * p_.vy[i], p_.z[i] += dt * p_.vz[i];
    p_.wx[i] += dt * tx * ii, p_.wy[i] += dt * ty * ii, p_.wz[i] += dt * tz * ii;
    if (wrap_and_displacement2(i) > limit) moved = 1;
  }
  step_max_wall_overlap_ = mo;
  rebuild_pending_ = moved != 0;
  time_s_ += dt;
}

// First half of a velocity-Verlet step for particle i: half kick with the force of the last
// evaluation, drift, wrap; returns whether i moved more than skin/2 since the list build.
inline bool DemSystem::vv_kick_drift(std::size_t i, double fx, double fy, double fz, double tx, double ty,
                                     double tz) {
  const double h = 0.5 * options_.dt_s, dt = options_.dt_s;
  const double hm = h * inv_mass_[i], hi = h * inv_inertia_[i];
  p_.vx[i] += hm * fx, p_.vy[i] += hm * fy, p_.vz[i] += hm * fz;
  p_.x[i] += dt * p_.vx[i], p_.y[i] += dt * p_.vy[i], p_.z[i] += dt * p_.vz[i];
  p_.wx[i] += hi * tx, p_.wy[i] += hi * ty, p_.wz[i] += hi * tz;
  return wrap_and_displacement2(i) > 0.25 * options_.skin_m * options_.skin_m;
}

// One velocity-Verlet step. With `drifted` the half kick and drift of this step were already
// done (fused into the previous step's last pass, which returned `moved`); with `fuse_next` the
// last pass also does the half kick and drift of the next step and returns whether a particle
// moved more than skin/2. The same operations on the same values in the same order as unfused
// steps: only the number of passes over memory changes.
bool DemSystem::step_velocity_verlet(bool drifted, bool moved_in, bool fuse_next) {
  if (!forces_valid_) evaluate_forces(false);
  const std::size_t n = p_.size();
  const double dt = options_.dt_s, h = 0.5 * options_.dt_s;
  int moved = moved_in ? 1 : 0;
  if (!drifted) {
    moved = 0;
#pragma omp parallel for schedule(static) reduction(max : moved) num_threads(threads()) if (parallel_)
    for (std::size_t i = 0; i < n; ++i)
      if (vv_kick_drift(i, p_.fx[i], p_.fy[i], p_.fz[i], p_.tx[i], p_.ty[i], p_.tz[i])) moved = 1;
  }
  time_s_ += dt;
  if (moved != 0) build_list();
  if (hook_) hook_(time_s_, p_, external_);
  pair_forces(true);
  const ContactKernel K = make_kernel(options_, derived_);
  double mo = 0.0;
  int moved_next = 0;
#pragma omp parallel for schedule(static) reduction(max : mo, moved_next) num_threads(threads()) if (parallel_)
  for (std::size_t i = 0; i < n; ++i) {
    double fx, fy, fz, tx, ty, tz, w;
    gather_particle(K, i, true, fx, fy, fz, tx, ty, tz, w);
    mo = std::max(mo, w);
    p_.fx[i] = fx, p_.fy[i] = fy, p_.fz[i] = fz, p_.tx[i] = tx, p_.ty[i] = ty, p_.tz[i] = tz;
    const double hm = h * inv_mass_[i], hi = h * inv_inertia_[i];
    p_.vx[i] += hm * fx, p_.vy[i] += hm * fy, p_.vz[i] += hm * fz;
    p_.wx[i] += hi * tx, p_.wy[i] += hi * ty, p_.wz[i] += hi * tz;
    // The next step's first half needs only particle i's own force: no other particle's gather
    // reads i's position or velocity (pair records are already computed).
    if (fuse_next && vv_kick_drift(i, fx, fy, fz, tx, ty, tz)) moved_next = 1;
  }
  step_max_wall_overlap_ = mo;
  return moved_next != 0;
}

DemSummary DemSystem::run(long steps) {
  require(steps >= 0, "dem run", "steps", steps, ">= 0");
  const auto t0 = std::chrono::steady_clock::now();
  const long rebuilds0 = rebuilds_;
  const long events0 = contact_events_;
  double max_overlap = 0;
  bool drifted = false, moved = false;
  for (long s = 0; s < steps; ++s) {
    if (options_.integrator == Integrator::kEuler) {
      step_euler();
    } else {
      const bool fuse = s + 1 < steps;  // never across run() calls: the state between them is whole steps
      moved = step_velocity_verlet(drifted, moved, fuse);
      drifted = fuse;
    }
    ++steps_;
    max_overlap = std::max({max_overlap, step_max_overlap_, step_max_wall_overlap_});
  }
  const auto t1 = std::chrono::steady_clock::now();
  run_max_overlap_ = std::max(run_max_overlap_, max_overlap);
  DemSummary s;
  s.steps = steps;
  s.wall_seconds = std::chrono::duration<double>(t1 - t0).count();
  s.particle_steps_per_s = s.wall_seconds > 0 ? static_cast<double>(p_.size()) * steps / s.wall_seconds : 0.0;
  s.list_rebuilds = rebuilds_ - rebuilds0;
  s.max_overlap_m = max_overlap;
  double d_min = 1e300;
  for (double r : p_.radius) d_min = std::min(d_min, 2.0 * r);
  s.max_overlap_fraction = max_overlap / d_min;
  s.kinetic_energy_j = kinetic_energy();
  s.rotational_energy_j = rotational_energy();
  s.contacts = contact_count();
  s.list_pairs = static_cast<long>(pair_i_.size());
  s.contact_events = contact_events_ - events0;
  return s;
}

double DemSystem::kinetic_energy() const {
  double e = 0;  // serial: the sum order is fixed
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
  return e;
}

double DemSystem::rotational_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 / inv_inertia_[i] * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
  return e;
}

long DemSystem::contact_count() const {
  long c = 0;
  for (std::size_t k = 0; k < pair_i_.size(); ++k) {
    const std::size_t i = pair_i_[k], j = pair_j_[k];
    double rx, ry, rz;
    separation(i, j, rx, ry, rz);
    const double rs = p_.radius[i] + p_.radius[j];
    if (rx * rx + ry * ry + rz * rz < rs * rs) ++c;
  }
  return c;
}

double DemSystem::elastic_energy() const {
  const double kn = options_.contact.kn_n_m;
  double e = 0;
  for (std::size_t k = 0; k < pair_i_.size(); ++k) {
    const std::size_t i = pair_i_[k], j = pair_j_[k];
    double rx, ry, rz;
    separation(i, j, rx, ry, rz);
    const double d = p_.radius[i] + p_.radius[j] - std::sqrt(rx * rx + ry * ry + rz * rz);
    if (d > 0) e += 0.5 * kn * d * d;
  }
  for (std::size_t i = 0; i < p_.size(); ++i) {
    for (std::size_t w = 0; w < plane_normals_.size(); ++w) {
      const auto& N = plane_normals_[w];
      const auto& P = options_.planes[w].point;
      const double d = p_.radius[i] - ((p_.x[i] - P[0]) * N[0] + (p_.y[i] - P[1]) * N[1] + (p_.z[i] - P[2]) * N[2]);
      if (d > 0) e += 0.5 * kn * d * d;
    }
    if (options_.cylinder) {
      const auto& C = *options_.cylinder;
      const double d = p_.radius[i] - (C.radius_m - std::hypot(p_.x[i] - C.cx_m, p_.y[i] - C.cy_m));
      if (d > 0) e += 0.5 * kn * d * d;
    }
  }
  return e;
}

double DemSystem::max_z() const { return *std::max_element(p_.z.begin(), p_.z.end()); }

// ---------------------------------------------------------------------------------------------
// Checkpoint state (save_state / restore_state).
namespace {

constexpr char kStateMagic[8] = {'E', 'C', 'T', 'D', 'E', 'M', 'S', 'T'};
constexpr std::uint32_t kByteOrderMark = 0x01020304u;
constexpr std::size_t kStateHeader = 8 + 4 + 4 + 8;  // magic, version, byte-order mark, payload size

std::uint64_t fnv1a(const std::uint8_t* b, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
  return h;
}

// Every option that can change a result, one "name=value" line each, doubles as hex floats (exact).
// DemOptions::threads is left out: results do not depend on it.
std::string options_text(const DemOptions& o) {
  std::ostringstream os;
  auto num = [&](const std::string& name, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%a", v);
    os << name << "=" << buf << "\n";
  };
  auto vec = [&](const std::string& name, const std::array<double, 3>& v) {
    for (int a = 0; a < 3; ++a) num(name + "[" + "xyz"[a] + "]", v[a]);
  };
  os << "contact.model=" << to_string(o.contact.model) << "\n";
  num("contact.kn_n_m", o.contact.kn_n_m);
  num("contact.mu", o.contact.mu);
  num("contact.en", o.contact.en);
  num("contact.et", o.contact.et);
  num("contact.kt_n_m", o.contact.kt_n_m);
  num("contact.gamma_n_1_s", o.contact.gamma_n_1_s);
  num("contact.gamma_t_1_s", o.contact.gamma_t_1_s);
  os << "contact.limit_normal_force=" << o.contact.limit_normal_force << "\n";
  os << "integrator=" << to_string(o.integrator) << "\n";
  num("dt_s", o.dt_s);
  num("skin_m", o.skin_m);
  vec("gravity_m_s2", o.gravity_m_s2);
  vec("box_lo_m", o.box_lo_m);
  vec("box_hi_m", o.box_hi_m);
  for (int a = 0; a < 3; ++a) os << "periodic[" << "xyz"[a] << "]=" << o.periodic[a] << "\n";
  os << "planes.size()=" << o.planes.size() << "\n";
  for (std::size_t k = 0; k < o.planes.size(); ++k) {
    vec("planes[" + std::to_string(k) + "].point", o.planes[k].point);
    vec("planes[" + std::to_string(k) + "].normal", o.planes[k].normal);
  }
  os << "cylinder=" << (o.cylinder ? "yes" : "no") << "\n";
  if (o.cylinder) {
    num("cylinder.cx_m", o.cylinder->cx_m);
    num("cylinder.cy_m", o.cylinder->cy_m);
    num("cylinder.radius_m", o.cylinder->radius_m);
  }
  num("max_dt_over_contact_time", o.max_dt_over_contact_time);
  num("initial_overlap_tolerance", o.initial_overlap_tolerance);
  return os.str();
}

class StateWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof(T));
  }
  template <class T>
  void put_array(const std::vector<T>& v) {  // length-prefixed
    put<std::uint64_t>(v.size());
    bytes(v.data(), v.size() * sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes(s.data(), s.size());
  }
  void bytes(const void* b, std::size_t len) {
    if (len == 0) return;
    const std::size_t at = out.size();
    out.resize(at + len);
    std::memcpy(out.data() + at, b, len);
  }
  std::vector<std::uint8_t> out;
};

class StateReader {
 public:
  StateReader(const std::uint8_t* b, std::size_t n) : b_(b), n_(n) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  // A length-prefixed array that must have `expected` elements.
  template <class T>
  std::vector<T> get_array(std::size_t expected, const char* what) {
    const std::uint64_t len = get<std::uint64_t>();
    if (len != expected)
      throw DataError(std::string("dem restore_state: ") + what + " has " + std::to_string(len) +
                      " entries, expected " + std::to_string(expected) + " (corrupt state)");
    need(len * sizeof(T));
    std::vector<T> v(len);
    if (len > 0) std::memcpy(v.data(), b_ + pos_, len * sizeof(T));
    pos_ += len * sizeof(T);
    return v;
  }
  std::string get_string() {
    const std::uint64_t len = get<std::uint64_t>();
    need(len);
    std::string s(reinterpret_cast<const char*>(b_ + pos_), len);
    pos_ += len;
    return s;
  }
  std::size_t remaining() const { return n_ - pos_; }

 private:
  void need(std::uint64_t k) const {
    if (k > n_ - pos_)
      throw DataError("dem restore_state: state ends early at byte " + std::to_string(pos_) +
                      " (truncated or corrupt)");
  }
  const std::uint8_t* b_;
  std::size_t n_, pos_ = 0;
};

// The first line where two option texts differ, for the message.
std::string first_difference(const std::string& saved, const std::string& now) {
  std::istringstream a(saved), b(now);
  std::string la, lb;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    if (!ga && !gb) return "";
    if (!ga) la = "(none)";
    if (!gb) lb = "(none)";
    if (la != lb) return "saved " + la + ", this system " + lb;
  }
}

constexpr int kParticleArrays = 17;  // x..wz, radius, mass, fx..tz

}  // namespace

std::vector<std::uint8_t> DemSystem::save_state() const {
  const std::size_t n = p_.size();
  StateWriter w;
  w.put<std::uint64_t>(n);
  w.put_string(options_text(options_));
  w.put(time_s_);
  w.put<std::int64_t>(steps_);
  w.put<std::int64_t>(rebuilds_);
  w.put<std::int64_t>(contact_events_);
  w.put<std::uint8_t>(forces_valid_ ? 1 : 0);
  w.put<std::uint8_t>(rebuild_pending_ ? 1 : 0);
  w.put(step_max_overlap_);
  w.put(step_max_wall_overlap_);
  w.put(run_max_overlap_);
  for (const auto* v : {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz, &p_.radius, &p_.mass,
                        &p_.fx, &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz})
    w.put_array(*v);
  w.put_array(p_.id);
  w.put_array(external_.fx);
  w.put_array(external_.fy);
  w.put_array(external_.fz);
  w.put_array(x_build_);
  w.put_array(y_build_);
  w.put_array(z_build_);
  // Pair history: the listed pairs with any non-zero history, previous normal or overlap.
  std::vector<std::size_t> keep;
  for (std::size_t k = 0; k < pair_i_.size(); ++k)
    if (hist_x_[k] != 0.0 || hist_y_[k] != 0.0 || hist_z_[k] != 0.0 || n0_x_[k] != 0.0 || n0_y_[k] != 0.0 ||
        n0_z_[k] != 0.0 || pair_overlap_[k] != 0.0)
      keep.push_back(k);
  w.put<std::uint64_t>(keep.size());
  for (std::size_t k : keep) {
    w.put<std::int32_t>(pair_i_[k]);
    w.put<std::int32_t>(pair_j_[k]);
    for (double v : {hist_x_[k], hist_y_[k], hist_z_[k], n0_x_[k], n0_y_[k], n0_z_[k], pair_overlap_[k]}) w.put(v);
  }
  // Wall history: the touch mask of every particle, then the history of each set bit (particle
  // order, wall order; the cylinder adds its previous normal). A clear bit means zero history.
  w.put_array(wall_touch_);
  const std::size_t nplanes = plane_normals_.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t wi = 0; wi < wall_hist_.size(); ++wi) {
      if (!(wall_touch_[i] & (1u << wi))) continue;
      for (int q = 0; q < 3; ++q) w.put(wall_hist_[wi][3 * i + q]);
      if (wi == nplanes)
        for (int q = 0; q < 3; ++q) w.put(cyl_n0_[3 * i + q]);
    }
  // Header + payload + checksum.
  StateWriter f;
  f.out.reserve(kStateHeader + w.out.size() + 8);
  f.bytes(kStateMagic, 8);
  f.put(kStateVersion);
  f.put(kByteOrderMark);
  f.put<std::uint64_t>(w.out.size());
  f.bytes(w.out.data(), w.out.size());
  f.put(fnv1a(f.out.data(), f.out.size()));
  std::vector<std::uint8_t> out = std::move(f.out);
  return out;
}

void DemSystem::restore_state(const std::vector<std::uint8_t>& bytes) {
  const std::string where = "dem restore_state: ";
  if (bytes.size() < kStateHeader + 8 || std::memcmp(bytes.data(), kStateMagic, 8) != 0)
    throw DataError(where + "not a DEM state (" + std::to_string(bytes.size()) +
                    " bytes, no ECTDEMST header)");
  StateReader h(bytes.data() + 8, kStateHeader - 8);
  const auto version = h.get<std::uint32_t>();
  const auto bom = h.get<std::uint32_t>();
  const auto payload = h.get<std::uint64_t>();
  if (version != kStateVersion)
    throw DataError(where + "state format version " + std::to_string(version) + ", this library reads version " +
                    std::to_string(kStateVersion));
  if (bom != kByteOrderMark) throw DataError(where + "state written on a machine of the other byte order");
  if (payload != bytes.size() - kStateHeader - 8)
    throw DataError(where + "state of " + std::to_string(bytes.size()) + " bytes, its header announces " +
                    std::to_string(kStateHeader + payload + 8) + " (truncated or corrupt)");
  std::uint64_t sum;
  std::memcpy(&sum, bytes.data() + bytes.size() - 8, 8);
  if (sum != fnv1a(bytes.data(), bytes.size() - 8)) throw DataError(where + "checksum mismatch (corrupt state)");

  StateReader r(bytes.data() + kStateHeader, payload);
  const std::size_t n = p_.size();
  const auto saved_n = r.get<std::uint64_t>();
  if (saved_n != n)
    throw DataError(where + "state of " + std::to_string(saved_n) + " particles, this system has " +
                    std::to_string(n) + " (construct it with the same particle count)");
  const std::string saved_options = r.get_string();
  const std::string now_options = options_text(options_);
  if (saved_options != now_options)
    throw DataError(where + "state saved with other options (" + first_difference(saved_options, now_options) +
                    "); construct the system with the options of the saved run (threads may differ)");
  // Read everything into temporaries first: this system is unchanged if anything is wrong.
  const double time_s = r.get<double>();
  const auto steps = r.get<std::int64_t>();
  const auto rebuilds = r.get<std::int64_t>();
  const auto events = r.get<std::int64_t>();
  const bool forces_valid = r.get<std::uint8_t>() != 0;
  const bool rebuild_pending = r.get<std::uint8_t>() != 0;
  const double step_mo = r.get<double>(), step_wmo = r.get<double>(), run_mo = r.get<double>();
  ParticleStore q;
  for (auto* v : {&q.x, &q.y, &q.z, &q.vx, &q.vy, &q.vz, &q.wx, &q.wy, &q.wz, &q.radius, &q.mass, &q.fx, &q.fy,
                  &q.fz, &q.tx, &q.ty, &q.tz})
    *v = r.get_array<double>(n, "a particle array");
  q.id = r.get_array<std::int64_t>(n, "the id array");
  ExternalForce ext;
  ext.fx = r.get_array<double>(n, "external fx");
  ext.fy = r.get_array<double>(n, "external fy");
  ext.fz = r.get_array<double>(n, "external fz");
  std::vector<double> xb = r.get_array<double>(n, "build x"), yb = r.get_array<double>(n, "build y"),
                      zb = r.get_array<double>(n, "build z");
  struct PairRecord {
    std::int32_t i, j;
    double v[7];
  };
  const auto npairs = r.get<std::uint64_t>();
  if (npairs > r.remaining() / (8 + 7 * 8)) throw DataError(where + "pair history count " + std::to_string(npairs) +
                                                            " exceeds the state size (corrupt state)");
  std::vector<PairRecord> pairs(npairs);
  for (auto& pr : pairs) {
    pr.i = r.get<std::int32_t>();
    pr.j = r.get<std::int32_t>();
    for (double& v : pr.v) v = r.get<double>();
    if (pr.i < 0 || pr.j <= pr.i || static_cast<std::size_t>(pr.j) >= n)
      throw DataError(where + "pair (" + std::to_string(pr.i) + ", " + std::to_string(pr.j) +
                      ") is not a pair i < j of this system (corrupt state)");
  }
  std::vector<std::uint32_t> touch = r.get_array<std::uint32_t>(n, "the wall touch mask");
  const std::size_t nwalls = wall_hist_.size(), nplanes = plane_normals_.size();
  std::vector<std::vector<double>> whist(nwalls, std::vector<double>(3 * n, 0.0));
  std::vector<double> cyl_n0(options_.cylinder ? 3 * n : 0, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (nwalls < 32 && (touch[i] >> nwalls) != 0)
      throw DataError(where + "wall touch mask of particle " + std::to_string(i) + " names a wall this system lacks");
    for (std::size_t wi = 0; wi < nwalls; ++wi) {
      if (!(touch[i] & (1u << wi))) continue;
      for (int c = 0; c < 3; ++c) whist[wi][3 * i + c] = r.get<double>();
      if (wi == nplanes)
        for (int c = 0; c < 3; ++c) cyl_n0[3 * i + c] = r.get<double>();
    }
  }
  if (r.remaining() != 0)
    throw DataError(where + std::to_string(r.remaining()) + " bytes left over after the state (corrupt state)");

  // Build the restored system in a copy and swap it in at the end: this system stays unchanged
  // if the saved history does not fit the rebuilt list.
  DemSystem t = *this;
  t.p_ = std::move(q);
  t.setup_particles();
  // The list from the saved build positions, into fresh arrays (no history carried over).
  std::vector<double> x_now = std::move(t.p_.x), y_now = std::move(t.p_.y), z_now = std::move(t.p_.z);
  t.p_.x = xb, t.p_.y = yb, t.p_.z = zb;
  t.row_start_.assign(n + 1, 0);
  t.pair_i_.clear(), t.pair_j_.clear();
  t.time_s_ = time_s, t.steps_ = static_cast<long>(steps);  // for the message if a build position is outside
  t.build_list();
  for (const auto& pr : pairs) {
    const auto b = t.pair_j_.begin() + t.row_start_[pr.i], e = t.pair_j_.begin() + t.row_start_[pr.i + 1];
    const auto it = std::lower_bound(b, e, pr.j);
    if (it == e || *it != pr.j)
      throw DataError(where + "pair (" + std::to_string(pr.i) + ", " + std::to_string(pr.j) +
                      ") of the saved history is not in the list rebuilt from the saved build positions "
                      "(corrupt state)");
    const std::size_t k = static_cast<std::size_t>(it - t.pair_j_.begin());
    t.hist_x_[k] = pr.v[0], t.hist_y_[k] = pr.v[1], t.hist_z_[k] = pr.v[2];
    t.n0_x_[k] = pr.v[3], t.n0_y_[k] = pr.v[4], t.n0_z_[k] = pr.v[5];
    t.pair_overlap_[k] = pr.v[6];
    t.ptouch_[k] = pr.v[6] != 0.0 ? 1 : 0;  // the next pass zeroes the overlap of a pair now apart
    t.ctouch_[static_cast<std::size_t>(t.col_slot_[k])] = t.ptouch_[k];
    t.phist_[k] = 1;
  }
  t.p_.x = std::move(x_now), t.p_.y = std::move(y_now), t.p_.z = std::move(z_now);
  t.x_build_ = std::move(xb), t.y_build_ = std::move(yb), t.z_build_ = std::move(zb);
  t.external_ = std::move(ext);
  t.wall_hist_ = std::move(whist);
  t.cyl_n0_ = std::move(cyl_n0);
  t.wall_touch_ = std::move(touch);
  t.rebuilds_ = static_cast<long>(rebuilds);
  t.contact_events_ = static_cast<long>(events);
  t.forces_valid_ = forces_valid;
  t.rebuild_pending_ = rebuild_pending;
  t.step_max_overlap_ = step_mo, t.step_max_wall_overlap_ = step_wmo, t.run_max_overlap_ = run_mo;
  *this = std::move(t);
}

}  // namespace ect::sim::dpm
