// Native core of the Pinocchio door-and-robot plant (cosim/door/plant.py): the RK4 sub-steps and
// the end-of-step outputs of the common paths (free arm, welded grasp, latched or unlatched door,
// non-hybrid fixed-step RK4) in one call per communication step.
//
// Why: per 1 ms step the plant's Python glue around Pinocchio (list conversions, small numpy
// operations, the Python-to-C++ crossings of ~10 Pinocchio calls per RK4 stage) cost ~4 times the
// rigid-body work itself. This file is the same arithmetic as plant.py's ``_deriv``,
// ``_forces``, ``_add_extra_forces`` (non-hybrid part), ``_after_substep`` (latch, door clamp,
// projection), ``_update_outputs`` and ``refresh``, in the same operation order where that is
// cheap to keep, so that both paths agree to round-off. Everything else (hybrid events, compliant
// grasp, solve_ivp, grasp closing, the force sensor) stays in Python.
//
// For the hybrid and compliant paths, whose event location calls plant._deriv ~90 times per
// step, dr_deriv is one state derivative in the current modes (the hybrid Coulomb terms with the
// holds and slip directions, the compliant contact force with its friction cap and grip ramp,
// the current constraint rows); Python pushes the modes (dr_set_mode) when they change and keeps
// all of the event and mode logic.
//
// Plain C ABI for ctypes (cosim/door/plant_core.py); errors never cross it as exceptions: a
// negative return and dr_error() give the message.
#include <pinocchio/multibody.hpp>

#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/contact-dynamics.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/serialization.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <string>

namespace {

using pinocchio::Data;
using pinocchio::Model;
using pinocchio::SE3;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr int NY = 19;
// state layout (plant.py): x, y, heading, q1..q5, door, handle, v, w, qd1..qd5, door', handle'
constexpr int IX = 0, IY = 1, ITH = 2, IQ = 3, IDOOR = 8, IHANDLE = 9;
constexpr int IV = 10, IW = 11, IQD = 12, IDOORD = 17, IHANDLED = 18;
constexpr int NOUT = 43;  // len(plant.REAL_OUTPUTS)
constexpr int NAUX = 3;   // lambda (force of the handle on the gripper, world axes)
constexpr auto LWA = pinocchio::LOCAL_WORLD_ALIGNED;

// tunable parameters, in the order of plant_core.PARAM_ORDER
struct Params {
  double cv, cc, fsmooth, fvs, fzero, dA, dw, klim, clim, cbase, cyaw, cdoor, kdoor, kh, ch,
      latch_thr, kp, kd, project, rw, track, door_closer, door_fric, h_preload, h_fric,
      latch_fric, crr, crr_v, handle_lever, latch_enabled, hinge_x, hinge_y;
  // compliant grasp (spring-damper, friction, grip ramp) and stick/slip friction of the arm
  double g_k, g_c, g_delay, g_ramp, g_force, g_mu, stick_slip;
  double q_lower[5], q_upper[5];
};
constexpr int NPARAM = sizeof(Params) / sizeof(double);

struct Rows {  // constraint rows of one (latched, welded) combination
  MatrixXd C;
  VectorXd drift, rdrift;
  int nfrozen;
};

// The current modes of the per-derivative path (dr_deriv), pushed by Python when they change:
// which contact (free / welded / compliant), the latch, the frozen coordinates (unit constraint
// rows, in plant._frozen's order, then the 3 welded grasp rows), the holds and slip directions.
struct Mode {
  bool set = false;
  int grasped = 0, welded = 0, latched = 0, hybrid = 0;
  int nfrozen = 1;
  int frozen[10] = {1};
  int locked[10] = {0};   // 1: held (plant.locks)
  double slip[10] = {0};  // plant.slip_dir (+1 / -1, 0 when absent)
  double t_grasp = 0.0;
  MatrixXd C;
  VectorXd drift;
};

struct Core {
  Model model;
  Data data;
  int f_grip = 0, f_anchor = 0, f_M = 0, f_base = 0;
  Params p{};
  bool have_params = false;
  Rows rows[2][2];  // [latched][welded]
  VectorXd q, v, Q, tau_nle;
  double err[3] = {0, 0, 0}, edot[3] = {0, 0, 0};
  // terms cache: the terms in data/rows are those of y_cache in mode (latched, welded)
  bool cache_valid = false;
  double y_cache[NY];
  int c_latched = -1, c_welded = -1;
  double k[4][NY], yt[NY];
  Mode mode;
  Data::Matrix6x Jg, Ja;  // frame Jacobians (per-derivative path)
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jr;  // gripper minus anchor, linear rows
  Eigen::Vector3d d, dd, n;  // compliant grasp: deflection, its rate, pressing direction
  std::string error;
};

inline double sgn_dz(double w, double f, double fz) { return w > fz ? f : (w < -fz ? -f : 0.0); }

void load(Core &c, const double *y) {
  const double th = y[ITH];
  double *q = c.q.data(), *v = c.v.data();
  q[0] = y[IX];
  q[1] = y[IY];
  q[2] = std::cos(th);
  q[3] = std::sin(th);
  for (int i = 0; i < 7; ++i) q[4 + i] = y[IQ + i];
  v[0] = y[IV];
  v[1] = 0.0;
  for (int i = 0; i < 8; ++i) v[2 + i] = y[IW + i];
}

// M, h and, when welded, the grasp rows J (gripper minus anchor, linear, world-aligned), the
// residual err, its rate edot and the Baumgarte drift gamma + kd edot + kp err (plant._terms).
void terms(Core &c, const double *y, int latched, int welded) {
  load(c, y);
  Model &m = c.model;
  Data &d = c.data;
  if (!welded) {
    pinocchio::crba(m, d, c.q);
    pinocchio::nonLinearEffects(m, d, c.q, c.v);
  } else {
    pinocchio::computeAllTerms(m, d, c.q, c.v);
    Rows &r = c.rows[latched][welded];
    Data::Matrix6x Jg = Data::Matrix6x::Zero(6, m.nv), Ja = Data::Matrix6x::Zero(6, m.nv);
    pinocchio::getFrameJacobian(m, d, c.f_grip, LWA, Jg);
    pinocchio::getFrameJacobian(m, d, c.f_anchor, LWA, Ja);
    const int nf = r.nfrozen;
    r.C.middleRows(nf, 3) = Jg.topRows(3) - Ja.topRows(3);
    if (latched) r.C.block(nf, 8, 3, 1).setZero();  // the door does not move while latched
    const Eigen::Vector3d g = pinocchio::getFrameClassicalAcceleration(m, d, c.f_grip, LWA).linear() -
                              pinocchio::getFrameClassicalAcceleration(m, d, c.f_anchor, LWA).linear();
    const Eigen::Vector3d e = pinocchio::updateFramePlacement(m, d, c.f_grip).translation() -
                              pinocchio::updateFramePlacement(m, d, c.f_anchor).translation();
    const Eigen::Vector3d ed = r.C.middleRows(nf, 3) * c.v;
    for (int i = 0; i < 3; ++i) {
      c.err[i] = e[i];
      c.edot[i] = ed[i];
      r.drift[nf + i] = g[i] + c.p.kd * ed[i] + c.p.kp * e[i];
    }
  }
  std::memcpy(c.y_cache, y, sizeof(c.y_cache));
  c.c_latched = latched;
  c.c_welded = welded;
  c.cache_valid = true;
}

void ensure_terms(Core &c, const double *y, int latched, int welded) {
  if (c.cache_valid && c.c_latched == latched && c.c_welded == welded &&
      std::memcmp(c.y_cache, y, sizeof(c.y_cache)) == 0)
    return;
  terms(c, y, latched, welded);
}

// generalised forces into c.Q (plant._forces and the non-hybrid part of _add_extra_forces)
void forces(Core &c, double t, const double *y, const double *u, int latched, const Mode *hm = nullptr) {
  const Params &p = c.p;
  const double dist = p.dA != 0.0 ? p.dA * std::sin(p.dw * t) : 0.0;
  double *Q = c.Q.data();
  for (int i = 0; i < 5; ++i) {
    const double w = y[IQD + i];
    double f = u[i] - p.cv * w - dist;
    if (p.cc != 0.0) {
      if (p.fsmooth != 0.0)
        f = f - p.cc * std::tanh(w / p.fvs);
      else
        f = f - sgn_dz(w, p.cc, p.fzero);
    }
    if (p.klim != 0.0) {
      const double qi = y[IQ + i];
      const double pen = std::min(qi - p.q_lower[i], 0.0) + std::max(qi - p.q_upper[i], 0.0);
      if (pen != 0.0) f -= p.klim * pen + p.clim * w;
    }
    Q[3 + i] = f;
  }
  const double tl = u[5], tr = u[6];
  Q[0] = (tl + tr) / p.rw - p.cbase * y[IV];
  Q[1] = 0.0;
  Q[2] = (tr - tl) * 0.5 * p.track / p.rw - p.cyaw * y[IW];
  Q[8] = latched ? 0.0 : -p.cdoor * y[IDOORD] - p.kdoor * y[IDOOR];
  Q[9] = -p.kh * y[IHANDLE] - p.ch * y[IHANDLED];
  // extras: door closer, handle preload, rolling resistance, hinge / handle / latch friction
  if (!latched) Q[8] -= p.door_closer;
  Q[9] += p.h_preload;
  if (p.crr != 0.0) Q[0] -= p.crr * std::tanh(y[IV] / p.crr_v);
  if (hm != nullptr && hm->hybrid) {
    // hybrid: the Coulomb force of each slipping coordinate in its mode's direction (held ones
    // carry theirs as a multiplier), replacing the sgn terms (plant._add_extra_forces)
    for (int i = 8; i < 10; ++i) {
      const double f = i == 8 ? p.door_fric : p.h_fric + (latched ? p.latch_fric : 0.0);
      if (f != 0.0 && !hm->locked[i] && !(i == 8 && latched)) Q[i] -= f * hm->slip[i];
    }
    if (p.stick_slip != 0.0)
      for (int i = 3; i < 8; ++i) {
        Q[i] += sgn_dz(y[9 + i], p.cc, p.fzero);  // undo the sgn term above
        if (!hm->locked[i]) Q[i] -= p.cc * hm->slip[i];
      }
    return;
  }
  const double f8 = latched ? 0.0 : p.door_fric;
  if (f8 != 0.0) Q[8] -= sgn_dz(y[IDOORD], f8, p.fzero);
  const double f9 = p.h_fric + (latched ? p.latch_fric : 0.0);
  if (f9 != 0.0) Q[9] -= sgn_dz(y[IHANDLED], f9, p.fzero);
}

// constrained accelerations (data.ddq, data.lambda_c) with the terms current
void accel(Core &c, double t, const double *y, const double *u, int latched, int welded) {
  forces(c, t, y, u, latched);
  Rows &r = c.rows[latched][welded];
  pinocchio::forwardDynamics(c.model, c.data, c.Q, r.C, r.drift);
}

// dy/dt from the state y and the accelerations a (10 Pinocchio velocity coordinates; a[1], the
// lateral base speed, is not a state)
void state_derivative(const double *y, const double *a, double *dy) {
  const double v = y[IV], th = y[ITH];
  dy[0] = v * std::cos(th);
  dy[1] = v * std::sin(th);
  dy[2] = y[IW];
  for (int i = 0; i < 7; ++i) dy[3 + i] = y[IQD + i];
  dy[10] = a[0];
  dy[11] = a[2];
  for (int i = 3; i < 10; ++i) dy[9 + i] = a[i];
}

// dy/dt at (t, y) into dy; the terms of y are reused when cached (plant._deriv)
void deriv(Core &c, double t, const double *y, const double *u, int latched, int welded, double *dy) {
  ensure_terms(c, y, latched, welded);
  accel(c, t, y, u, latched, welded);
  c.cache_valid = false;  // the next stage moves y (and stage 1 recomputes unless it matches)
  state_derivative(y, c.data.ddq.data(), dy);
  if (latched) dy[17] = 0.0;  // a[8]: the frozen door
}

// -M^-1 J^T (J M^-1 J^T)^-1 r along the admissible motions (plant._constraint_correction)
void correction(Core &c, const double *res, int latched, double *dv) {
  Rows &r = c.rows[latched][1];
  r.rdrift.setZero();
  for (int i = 0; i < 3; ++i) r.rdrift[r.nfrozen + i] = res[i];
  c.tau_nle = c.data.nle;
  pinocchio::forwardDynamics(c.model, c.data, c.tau_nle, r.C, r.rdrift);
  for (int i = 0; i < 10; ++i) dv[i] = c.data.ddq[i];
  dv[1] = 0.0;
  if (latched) dv[8] = 0.0;
}

// one RK4 sub-step and plant._after_substep; returns 1 latch released, 2 latch closed, 0 none
int substep(Core &c, double tk, double dt, double *y, const double *u, int &latched, int welded) {
  const double hdt = 0.5 * dt;
  double *k1 = c.k[0], *k2 = c.k[1], *k3 = c.k[2], *k4 = c.k[3], *yt = c.yt;
  deriv(c, tk, y, u, latched, welded, k1);
  for (int i = 0; i < NY; ++i) yt[i] = k1[i] * hdt + y[i];
  deriv(c, tk + hdt, yt, u, latched, welded, k2);
  for (int i = 0; i < NY; ++i) yt[i] = k2[i] * hdt + y[i];
  deriv(c, tk + hdt, yt, u, latched, welded, k3);
  for (int i = 0; i < NY; ++i) yt[i] = k3[i] * dt + y[i];
  deriv(c, tk + dt, yt, u, latched, welded, k4);
  const double s = dt / 6.0;
  for (int i = 0; i < NY; ++i) y[i] = y[i] + ((((k2[i] + k3[i]) * 2.0) + k1[i]) + k4[i]) * s;
  // latch and door stop (before the projection, which then repairs the grasp)
  int event = 0;
  const Params &p = c.p;
  if (latched) {
    if (y[IHANDLE] <= -p.latch_thr) {
      latched = 0;
      event = 1;
    }
  } else {
    if (y[IDOOR] < 0.0 || (y[IDOOR] == 0.0 && y[IDOORD] < 0.0)) {
      y[IDOOR] = 0.0;
      if (y[IDOORD] < 0.0) y[IDOORD] = 0.0;
    }
    if (p.latch_enabled != 0.0 && y[IDOOR] <= 0.0 && y[IHANDLE] > -p.latch_thr) {
      y[IDOOR] = 0.0;
      y[IDOORD] = 0.0;
      latched = 1;
      event = 2;
    }
  }
  terms(c, y, latched, welded);  // the next stage 1 (or the outputs) reuse them
  if (welded && p.project != 0.0) {
    const double me = std::max({std::fabs(c.err[0]), std::fabs(c.err[1]), std::fabs(c.err[2])});
    const double md = std::max({std::fabs(c.edot[0]), std::fabs(c.edot[1]), std::fabs(c.edot[2])});
    if (me > 1e-10 || md > 1e-9) {
      double dq[10], dv[10];
      const double e[3] = {c.err[0], c.err[1], c.err[2]}, ed[3] = {c.edot[0], c.edot[1], c.edot[2]};
      correction(c, e, latched, dq);
      correction(c, ed, latched, dv);
      const double th = y[ITH];
      y[IX] += dq[0] * std::cos(th);
      y[IY] += dq[0] * std::sin(th);
      y[ITH] += dq[2];
      for (int i = 0; i < 7; ++i) y[IQ + i] += dq[3 + i];
      y[IV] += dv[0];
      y[IW] += dv[2];
      for (int i = 0; i < 7; ++i) y[IQD + i] += dv[3 + i];
      terms(c, y, latched, welded);
    }
  }
  return event;
}

// end-of-step outputs in plant.REAL_OUTPUTS order, then lambda (plant._update_outputs, refresh)
void outputs(Core &c, double t, const double *y, const double *u, int latched, int welded, double *out) {
  ensure_terms(c, y, latched, welded);
  Model &m = c.model;
  Data &d = c.data;
  const Params &p = c.p;
  double lam[3] = {0, 0, 0}, tauc[5] = {0, 0, 0, 0, 0}, cfn = 0.0, resid = 0.0, stop = 0.0;
  double ke, pe;
  if (welded) {
    accel(c, t, y, u, latched, welded);
    const Rows &r = c.rows[latched][welded];
    for (int i = 0; i < 3; ++i) lam[i] = d.lambda_c[r.nfrozen + i];
    cfn = std::sqrt(lam[0] * lam[0] + lam[1] * lam[1] + lam[2] * lam[2]);
    resid = std::sqrt(c.err[0] * c.err[0] + c.err[1] * c.err[1] + c.err[2] * c.err[2]);
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 3; ++i) tauc[j] += lam[i] * r.C(r.nfrozen + i, 3 + j);
    if (latched) stop = d.lambda_c[1];  // the door's hold (frozen rows: lateral, door)
    ke = d.kinetic_energy;  // computeAllTerms: the kinematics and energies of this state
    pe = d.potential_energy;
  } else {
    load(c, y);
    pinocchio::forwardKinematics(m, d, c.q, c.v);  // leaves M and h (the cached terms) alone
    ke = pinocchio::computeKineticEnergy(m, d);
    pe = pinocchio::computePotentialEnergy(m, d);
  }
  const SE3 Mg = pinocchio::updateFramePlacement(m, d, c.f_M).actInv(pinocchio::updateFramePlacement(m, d, c.f_grip));
  const Eigen::Matrix3d &R = Mg.rotation();
  double eu[3];
  const double cz = std::min(1.0, std::max(-1.0, R(2, 2)));
  const double sb = std::hypot(R(0, 2), R(1, 2));
  if (sb > 1e-12) {
    eu[0] = std::atan2(R(1, 2), R(0, 2));
    eu[1] = std::atan2(sb, cz);
    eu[2] = std::atan2(R(2, 1), -R(2, 0));
  } else {
    eu[0] = 0.0;
    eu[1] = std::atan2(sb, cz);
    eu[2] = cz > 0 ? std::atan2(R(1, 0), R(0, 0)) : std::atan2(-R(1, 0), -R(0, 0));
  }
  const double lat = pinocchio::getFrameVelocity(m, d, c.f_base, pinocchio::LOCAL).linear()[1];
  double cf[3] = {0, 0, 0};
  if (welded) {
    const Eigen::Vector3d pa = pinocchio::updateFramePlacement(m, d, c.f_anchor).translation();
    const double r0 = pa[0] - p.hinge_x, r1 = pa[1] - p.hinge_y;
    const double nr = std::hypot(r0, r1);
    const double er0 = r0 / nr, er1 = r1 / nr;
    cf[0] = -lam[0] * er0 - lam[1] * er1;
    cf[1] = -lam[0] * er1 + lam[1] * er0;
    cf[2] = -lam[2];
  }
  const double hh = y[IHANDLE], dd = y[IDOOR];
  const double energy = ke + pe + 0.5 * p.kh * (hh * hh) + 0.5 * p.kdoor * (dd * dd) + p.door_closer * dd -
                        p.h_preload * hh;
  int k = 0;
  for (int i = 0; i < 5; ++i) out[k++] = y[IQ + i];
  for (int i = 0; i < 5; ++i) out[k++] = y[IQD + i];
  for (int i = 0; i < 3; ++i) out[k++] = y[IX + i];
  out[k++] = y[IV];
  out[k++] = y[IW];
  out[k++] = lat;
  for (int i = 0; i < 3; ++i) out[k++] = Mg.translation()[i];
  for (int i = 0; i < 3; ++i) out[k++] = eu[i];
  for (int i = 0; i < 3; ++i) out[k++] = cf[i];
  out[k++] = cfn;
  out[k++] = resid;
  out[k++] = hh;
  out[k++] = dd;
  out[k++] = energy;
  for (int i = 0; i < 5; ++i) out[k++] = tauc[i];
  for (int i = 0; i < 3; ++i) out[k++] = cf[i];  // contact_force_measured (no sensor model here)
  out[k++] = (-p.kh * hh + p.h_preload) / p.handle_lever;
  out[k++] = 0.0;  // grip_force (compliant grasp only)
  out[k++] = 0.0;  // grasp_slip (compliant grasp only)
  out[k++] = stop;
  out[k++] = 0.0;  // hybrid_events (hybrid mode only)
  for (int i = 0; i < 3; ++i) out[k++] = lam[i];
}

// ---- per-derivative path: one state derivative in the modes Python pushed (dr_set_mode), for
// the paths whose logic stays in Python (hybrid events, compliant grasp): plant._deriv with its
// _terms, _contact_kinematics, _forces, _add_extra_forces, _contact_force and forwardDynamics.

// grip (squeeze) force at t: 0 until the clench starts, then a Hermite ramp (plant._grip)
double grip(const Core &c, double t) {
  const Params &p = c.p;
  const double t0 = c.mode.t_grasp + p.g_delay;
  if (t <= t0) return 0.0;
  if (p.g_ramp <= 0 || t >= t0 + p.g_ramp) return p.g_force;
  const double s = (t - t0) / p.g_ramp;
  return p.g_force * (3 * s * s - 2 * std::pow(s, 3.0));
}

// the terms of y in the current mode (plant._terms, _contact_kinematics)
void mode_terms(Core &c, const double *y) {
  load(c, y);
  Model &m = c.model;
  Data &d = c.data;
  Mode &md = c.mode;
  if (!md.grasped) {
    pinocchio::crba(m, d, c.q);
    pinocchio::nonLinearEffects(m, d, c.q, c.v);
    return;
  }
  pinocchio::computeAllTerms(m, d, c.q, c.v);
  c.Jg.setZero();
  c.Ja.setZero();
  pinocchio::getFrameJacobian(m, d, c.f_grip, LWA, c.Jg);
  pinocchio::getFrameJacobian(m, d, c.f_anchor, LWA, c.Ja);
  const Eigen::Vector3d e = pinocchio::updateFramePlacement(m, d, c.f_grip).translation() -
                            pinocchio::updateFramePlacement(m, d, c.f_anchor).translation();
  if (!md.welded) {  // compliant: deflection, its rate and the pressing direction
    c.Jr = c.Jg.topRows(3) - c.Ja.topRows(3);
    const Eigen::Vector3d nn = -c.Ja.block(0, 9, 3, 1);
    c.n = nn / std::sqrt(nn.dot(nn));
    c.d = e;
    c.dd = c.Jr * c.v;
    return;
  }
  const int nf = md.nfrozen;
  md.C.middleRows(nf, 3) = c.Jg.topRows(3) - c.Ja.topRows(3);
  if (md.latched) md.C.block(nf, 8, 3, 1).setZero();  // the door does not move while latched
  const Eigen::Vector3d g = pinocchio::getFrameClassicalAcceleration(m, d, c.f_grip, LWA).linear() -
                            pinocchio::getFrameClassicalAcceleration(m, d, c.f_anchor, LWA).linear();
  const Eigen::Vector3d ed = md.C.middleRows(nf, 3) * c.v;
  for (int i = 0; i < 3; ++i) md.drift[nf + i] = g[i] + c.p.kd * ed[i] + c.p.kp * e[i];
}

// the compliant contact force on the handle (plant._contact_force): lam = -f and the contact
// state (touching, excess over the friction cap, grip force) into aux[0..5]; Q += Jr^T (-f)
void contact_force(Core &c, double t, double *aux) {
  const Params &p = c.p;
  Eigen::Vector3d f = p.g_k * c.d + p.g_c * c.dd;
  const Eigen::Vector3d &n = c.n;
  const double P = f.dot(n);
  const double Ng = grip(c, t);
  if (Ng <= 0.0 && P <= 0.0) {
    f.setZero();
    aux[3] = 0.0;
    aux[4] = 0.0;
  } else {
    const Eigen::Vector3d ft = f - P * n;
    const double cap = p.g_mu * (Ng + std::max(P, 0.0));
    const double nt = std::sqrt(ft.dot(ft));
    if (nt > cap) f = f - ft * (1.0 - cap / nt);
    aux[3] = 1.0;
    aux[4] = nt - cap;
  }
  aux[5] = Ng;
  for (int i = 0; i < 3; ++i) aux[i] = -f[i];
  c.Q.noalias() += c.Jr.transpose() * (-f);
}

// dy/dt at (t, y) in the current mode; the multipliers (all rows) into lc, lam and the contact
// state into aux (compliant grasp)
void mode_deriv(Core &c, double t, const double *y, const double *u, double *dy, double *lc, double *aux) {
  Mode &md = c.mode;
  mode_terms(c, y);
  c.cache_valid = false;  // data no longer holds dr_step's cached terms
  forces(c, t, y, u, md.latched, &md);
  if (md.grasped && !md.welded) contact_force(c, t, aux);
  pinocchio::forwardDynamics(c.model, c.data, c.Q, md.C, md.drift);
  state_derivative(y, c.data.ddq.data(), dy);
  for (int r = 0; r < md.nfrozen; ++r)  // frozen accelerations are exactly 0 (a[1] is not in dy)
    if (md.frozen[r] >= 3) dy[9 + md.frozen[r]] = 0.0;
  const int nr = static_cast<int>(md.C.rows());
  for (int r = 0; r < nr; ++r) lc[r] = c.data.lambda_c[r];
}

template <class F>
int guarded(void *h, F &&f) {
  Core *c = static_cast<Core *>(h);
  try {
    return f(*c);
  } catch (const std::exception &exc) {
    c->error = exc.what();
  } catch (...) {
    c->error = "unknown C++ exception";
  }
  return -1;
}

}  // namespace

extern "C" {

// A core for the serialised model (pinocchio::Model::saveToString); frames: gripper, grasp
// anchor, arm base {M}, vehicle base. Null (and the message in err, up to n bytes) on failure.
void *dr_create(const char *model_text, const int *frames, char *err, int n) {
  try {
    Core *c = new Core();
    c->model.loadFromString(std::string(model_text));
    if (c->model.nq != 11 || c->model.nv != 10)
      throw std::runtime_error("plant core: expected nq = 11, nv = 10, got nq = " +
                               std::to_string(c->model.nq) + ", nv = " + std::to_string(c->model.nv));
    c->data = Data(c->model);
    c->f_grip = frames[0];
    c->f_anchor = frames[1];
    c->f_M = frames[2];
    c->f_base = frames[3];
    const int nv = c->model.nv;
    c->q = VectorXd::Zero(c->model.nq);
    c->v = VectorXd::Zero(nv);
    c->Q = VectorXd::Zero(nv);
    c->tau_nle = VectorXd::Zero(nv);
    c->Jg = Data::Matrix6x::Zero(6, nv);
    c->Ja = Data::Matrix6x::Zero(6, nv);
    c->Jr = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nv);
    for (int latched = 0; latched < 2; ++latched)
      for (int welded = 0; welded < 2; ++welded) {
        Rows &r = c->rows[latched][welded];
        r.nfrozen = latched ? 2 : 1;
        const int nr = r.nfrozen + (welded ? 3 : 0);
        r.C = MatrixXd::Zero(nr, nv);
        r.C(0, 1) = 1.0;  // lateral base speed
        if (latched) r.C(1, 8) = 1.0;  // door
        r.drift = VectorXd::Zero(nr);
        r.rdrift = VectorXd::Zero(nr);
      }
    return c;
  } catch (const std::exception &exc) {
    std::snprintf(err, n, "%s", exc.what());
  } catch (...) {
    std::snprintf(err, n, "unknown C++ exception");
  }
  return nullptr;
}

void dr_destroy(void *h) { delete static_cast<Core *>(h); }

const char *dr_error(void *h) { return static_cast<Core *>(h)->error.c_str(); }

// the Pinocchio the core was compiled against (the binding refuses another one's models)
const char *dr_pinocchio_version() { return PINOCCHIO_VERSION; }

int dr_sizes(int *out) {  // (state, real outputs, aux, parameters): checked by the binding
  out[0] = NY;
  out[1] = NOUT;
  out[2] = NAUX;
  out[3] = NPARAM;
  return 0;
}

int dr_set_params(void *h, const double *values, int n) {
  return guarded(h, [&](Core &c) {
    if (n != NPARAM) throw std::runtime_error("plant core: wrong parameter count");
    std::memcpy(&c.p, values, sizeof(Params));
    c.have_params = true;
    c.cache_valid = false;
    return 0;
  });
}

// the grasp anchor's placement in the handle frame (set when a grasp closes)
int dr_set_anchor(void *h, const double *local) {
  return guarded(h, [&](Core &c) {
    c.model.frames[c.f_anchor].placement = SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(local[0], local[1], local[2]));
    c.cache_valid = false;
    return 0;
  });
}

// n equal RK4 sub-steps over [t, t + h] (inputs u = tau[5], tau_wheel[2] held), the state y
// updated in place, then the outputs at t + h into out (NOUT + NAUX). *latched is updated; each latch
// change is written to events as (time, kind: 1 released / 2 closed, handle angle), at most
// max_events. Returns the number of latch changes, -1 on an error (dr_error), -2 for a
// non-finite state.
int dr_step(void *h, double t, double hstep, int n, double *y, const double *u, int *latched, int welded,
            double *out, double *events, int max_events) {
  return guarded(h, [&](Core &c) {
    if (!c.have_params) throw std::runtime_error("plant core: parameters not set");
    int lat = *latched, nev = 0;
    const double dt = hstep / n;
    for (int k = 0; k < n; ++k) {
      const double tk = t + k * dt;
      const int ev = substep(c, tk, dt, y, u, lat, welded);
      if (ev && nev < max_events) {
        events[3 * nev] = tk + dt;
        events[3 * nev + 1] = ev;
        events[3 * nev + 2] = y[IHANDLE];
        ++nev;
      }
    }
    *latched = lat;
    double s = 0.0;
    for (int i = 0; i < NY; ++i) s += y[i] * y[i];
    if (!std::isfinite(s)) return -2;
    outputs(c, t + hstep, y, u, lat, welded, out);
    return nev;
  });
}

// the outputs at (t, y) alone (after initialisation or a change made in Python)
int dr_outputs(void *h, double t, const double *y, const double *u, int latched, int welded, double *out) {
  return guarded(h, [&](Core &c) {
    if (!c.have_params) throw std::runtime_error("plant core: parameters not set");
    outputs(c, t, y, u, latched, welded, out);
    return 0;
  });
}

// The modes of dr_deriv. flags: grasped, welded, latched, hybrid; frozen[nfrozen]: the frozen
// velocity coordinates in row order; locked[10], slip[10]: the holds and slip directions by
// velocity index; t_grasp: when the grasp closed; anchor[3]: the anchor in the handle frame.
int dr_set_mode(void *h, const int *flags, const int *frozen, int nfrozen, const int *locked, const double *slip,
                double t_grasp, const double *anchor) {
  return guarded(h, [&](Core &c) {
    if (nfrozen < 1 || nfrozen > 10) throw std::runtime_error("plant core: bad frozen count");
    Mode &md = c.mode;
    md.grasped = flags[0];
    md.welded = flags[1];
    md.latched = flags[2];
    md.hybrid = flags[3];
    md.nfrozen = nfrozen;
    const int nv = c.model.nv;
    md.C = MatrixXd::Zero(nfrozen + (md.welded ? 3 : 0), nv);
    md.drift = VectorXd::Zero(md.C.rows());
    for (int r = 0; r < nfrozen; ++r) {
      if (frozen[r] < 0 || frozen[r] >= nv) throw std::runtime_error("plant core: bad frozen index");
      md.frozen[r] = frozen[r];
      md.C(r, frozen[r]) = 1.0;
    }
    for (int i = 0; i < 10; ++i) {
      md.locked[i] = locked[i];
      md.slip[i] = slip[i];
    }
    md.t_grasp = t_grasp;
    c.model.frames[c.f_anchor].placement =
        SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(anchor[0], anchor[1], anchor[2]));
    c.cache_valid = false;
    md.set = true;
    return 0;
  });
}

// One state derivative dy (NY) at (t, y) with the inputs u in the modes of dr_set_mode; the
// constraint multipliers (one per row: frozen, then welded grasp) into lc (at most 13) and
// lambda plus the compliant contact state (touching, excess, grip force) into aux (6).
int dr_deriv(void *h, double t, const double *y, const double *u, double *dy, double *lc, double *aux) {
  return guarded(h, [&](Core &c) {
    if (!c.have_params || !c.mode.set) throw std::runtime_error("plant core: parameters or mode not set");
    mode_deriv(c, t, y, u, dy, lc, aux);
    return 0;
  });
}

}  // extern "C"
