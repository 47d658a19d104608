/* Door-and-robot plant on MuJoCo: model loading, forces, stepping, events and outputs.
 *
 * Two MJCF variants from the same URDFs (cosim/door/native/mjcf.py): "contact" (door_robot.xml:
 * wheels rolling on the floor, two pads closing on the lever, limits as stops) and "ideal"
 * (door_robot_ideal.xml: the Pinocchio plant's structure, for cross-validation). All generalised
 * forces of the inputs, the joint friction, the disturbance, the door closer and (ideal model)
 * the exact lateral no-slip force of the planar base are written into qfrc_applied by a control
 * callback, i.e. at every stage of every integrator step. */
#include "dr_core.h"

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DR_MAGIC 0x5D0012ABCDEF
#define V(name) (p->v[VR_P_##name])

static void dr_control(const mjModel* m, mjData* d);

/* ------------------------------------------------------------------ errors */
static __thread jmp_buf* dr_jmp = NULL;
static __thread char dr_errmsg[1024];
static __thread dr_plant* dr_current = NULL;

static void dr_mj_error(const char* msg) {
  snprintf(dr_errmsg, sizeof dr_errmsg, "%s", msg);
  if (dr_jmp) longjmp(*dr_jmp, 1);
  /* not inside a guarded call: nothing sane to return to */
  fprintf(stderr, "DoorRobotNative: MuJoCo error outside a guarded call: %s\n", msg);
  abort();
}

static void dr_mj_warning(const char* msg) {
  if (dr_current) dr_logf(dr_current, DR_WARNING, "MuJoCo warning: %s", msg);
}

void dr_logf(dr_plant* p, int status, const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (p && p->log) {
    if (status == DR_OK && !p->debug) return;
    p->log(p->log_env, status, status == DR_ERROR ? "logStatusError"
                               : status == DR_WARNING ? "logStatusWarning" : "logEvents", buf);
  }
}

/* MuJoCo's hooks are process globals of libmujoco, which another copy of this FMU (another
 * unzip folder) or the mujoco Python package may share: point them at this copy whenever it
 * calls into MuJoCo, and let go of them when its last instance is freed */
static int dr_instances = 0;
static void dr_hooks(void) {
  mju_user_error = dr_mj_error;
  mju_user_warning = dr_mj_warning;
  mjcb_control = dr_control;
}
static void dr_unhook(void) {
  if (mju_user_error == dr_mj_error) mju_user_error = NULL;
  if (mju_user_warning == dr_mj_warning) mju_user_warning = NULL;
  if (mjcb_control == dr_control) mjcb_control = NULL;
}

/* guarded calls are not nested; the thread-locals are cleared after each one, so that nothing
 * stale survives (e.g. across a dlclose/dlopen of this library) */
#define GUARD_BEGIN(p)                                                   \
  dr_hooks();                                                            \
  jmp_buf jb_;                                                           \
  dr_jmp = &jb_;                                                         \
  dr_current = (p);                                                      \
  if (setjmp(jb_)) {                                                     \
    dr_jmp = NULL;                                                       \
    dr_current = NULL;                                                   \
    dr_logf((p), DR_ERROR, "MuJoCo error: %s", dr_errmsg);               \
    return DR_ERROR;                                                     \
  }
#define GUARD_END()        \
  dr_jmp = NULL;           \
  dr_current = NULL;

/* ------------------------------------------------------------------ forces */
static dr_plant* plant_of(const mjData* d) {
  dr_plant* p;
  if (!d->userdata || d->userdata[0] != (mjtNum)DR_MAGIC) return NULL;
  memcpy(&p, &d->userdata[1], sizeof p);
  return p;
}

static void dr_control(const mjModel* m, mjData* d) {
  dr_plant* p = plant_of(d);
  if (!p) return;
  mjtNum* f = d->qfrc_applied;
  mju_zero(f, m->nv);
  const double* v = p->v;
  double cc = V(friction_coulomb), fz = V(friction_zero_velocity);
  double A = V(disturbance_amplitude), w = V(disturbance_frequency);
  double dist = A != 0.0 ? A * sin(w * d->time) : 0.0;
  /* viscous friction is MuJoCo joint damping (implicit in implicitfast); Coulomb friction is here
   * only without stick-slip (with it: MuJoCo frictionloss rows, apply_tunables) */
  if (V(friction_stick_slip) != 0.0 || V(friction_smooth) != 0.0) cc = 0.0;
  for (int i = 0; i < 5; i++) {
    int k = p->dof_arm[i];
    double qd = d->qvel[k];
    double sg = fabs(qd) < fz ? 0.0 : (qd > 0 ? 1.0 : -1.0);
    f[k] = v[VR_tau_1 + i] - cc * sg - dist;
  }
  double th = d->qpos[p->qp_base_yaw], c = cos(th), s = sin(th);
  double xd = d->qvel[p->dof_base_x], yd = d->qvel[p->dof_base_y], wd = d->qvel[p->dof_base_yaw];
  double vf = c * xd + s * yd;
  double tl = v[VR_tau_wheel_1], tr = v[VR_tau_wheel_2];
  double F = -V(base_damping) * vf, Tz = -V(base_yaw_damping) * wd;
  if (p->contact) {
    f[p->dof_wl] += tl;
    f[p->dof_wr] += tr;
    double g = v[VR_grasp] != 0.0 ? V(pad_grip_force) : -2.0;  /* closing force / a light opening force */
    f[p->dof_fa] += g;
    f[p->dof_fb] += g;
  } else {
    F += (tl + tr) / DR_WHEEL_RADIUS;
    Tz += (tr - tl) * DR_TRACK_WIDTH / (2.0 * DR_WHEEL_RADIUS);
  }
  f[p->dof_base_x] += F * c;
  f[p->dof_base_y] += F * s;
  f[p->dof_base_yaw] += Tz;
  /* door closer: a constant closing torque while the latch is open (the Pinocchio plant's rule; at
   * 0 the door stop takes it), the handle spring's preload */
  if (!p->latched) f[p->dof_door] -= V(door_closer_preload);
  f[p->dof_handle] += V(handle_preload);
  if (!p->contact) {
    /* exact lateral no-slip force of the planar base: a qdd + adot qd = -k v_lat with the row
     * a = (-s, c) on (x, y); the smooth force is applied + passive - bias (no actuators) */
    int nv = m->nv;
    mjtNum *u = p->tmp1, *e = p->tmp2;
    /* + the constraint forces (the grasp weld) of the previous solve: the solver runs after this
     * callback, so they lag by one stage; exact at rest, the feedback below takes the rest */
    for (int i = 0; i < nv; i++) e[i] = f[i] + d->qfrc_passive[i] - d->qfrc_bias[i] + (p->grasped ? d->qfrc_constraint[i] : 0.0);
    mj_solveM(m, d, u, e, 1);
    double au = -s * u[p->dof_base_x] + c * u[p->dof_base_y];
    mju_zero(e, nv);
    e[p->dof_base_x] = -s;
    e[p->dof_base_y] = c;
    mj_solveM(m, d, e, e, 1);
    double aw = -s * e[p->dof_base_x] + c * e[p->dof_base_y];
    double vlat = -s * xd + c * yd;
    double lam = (vf * wd - V(lateral_stabilization) * vlat - au) / aw;
    f[p->dof_base_x] += -s * lam;
    f[p->dof_base_y] += c * lam;
  }
}

/* ------------------------------------------------------------------ setup */
static int jid(dr_plant* p, const char* name, int required) {
  int id = mj_name2id(p->m, mjOBJ_JOINT, name);
  if (id < 0 && required) dr_logf(p, DR_ERROR, "MJCF has no joint %s", name);
  return id;
}

static int lookup(dr_plant* p) {
  mjModel* m = p->m;
  static const char* arm[5] = {"joint1", "joint2", "joint3", "joint4", "joint5"};
  if ((p->j_base_x = jid(p, "base_x", 1)) < 0 || (p->j_base_y = jid(p, "base_y", 1)) < 0 ||
      (p->j_base_yaw = jid(p, "base_yaw", 1)) < 0 || (p->j_door = jid(p, "door_hinge", 1)) < 0 ||
      (p->j_handle = jid(p, "handle_joint", 1)) < 0)
    return DR_ERROR;
  for (int i = 0; i < 5; i++) {
    if ((p->j_arm[i] = jid(p, arm[i], 1)) < 0) return DR_ERROR;
    p->dof_arm[i] = m->jnt_dofadr[p->j_arm[i]];
    p->qp_arm[i] = m->jnt_qposadr[p->j_arm[i]];
  }
  p->j_base_z = jid(p, "base_z", 0);
  p->dof_base_x = m->jnt_dofadr[p->j_base_x];
  p->dof_base_y = m->jnt_dofadr[p->j_base_y];
  p->dof_base_yaw = m->jnt_dofadr[p->j_base_yaw];
  p->dof_door = m->jnt_dofadr[p->j_door];
  p->dof_handle = m->jnt_dofadr[p->j_handle];
  p->qp_base_x = m->jnt_qposadr[p->j_base_x];
  p->qp_base_y = m->jnt_qposadr[p->j_base_y];
  p->qp_base_z = p->j_base_z >= 0 ? m->jnt_qposadr[p->j_base_z] : -1;
  p->qp_base_yaw = m->jnt_qposadr[p->j_base_yaw];
  p->qp_door = m->jnt_qposadr[p->j_door];
  p->qp_handle = m->jnt_qposadr[p->j_handle];
  p->b_handle = mj_name2id(m, mjOBJ_BODY, "handle");
  int bdf = mj_name2id(m, mjOBJ_BODY, "door_frame");
  if (bdf < 0) {
    dr_logf(p, DR_ERROR, "MJCF has no body door_frame");
    return DR_ERROR;
  }
  p->hinge_xy[0] = m->body_pos[3 * bdf];
  p->hinge_xy[1] = m->body_pos[3 * bdf + 1];
  p->b_gripper = mj_name2id(m, mjOBJ_BODY, "gripper");
  p->s_M = mj_name2id(m, mjOBJ_SITE, "arm_base");
  p->s_tip = mj_name2id(m, mjOBJ_SITE, "gripper_tip");
  p->s_handle_tip = mj_name2id(m, mjOBJ_SITE, "handle_tip");
  if (p->s_handle_tip >= 0) p->lever = m->site_pos[3 * p->s_handle_tip + 1];
  p->eq_latch = mj_name2id(m, mjOBJ_EQUALITY, "latch");
  p->eq_grasp = mj_name2id(m, mjOBJ_EQUALITY, "grasp");
  if (p->b_handle < 0 || p->b_gripper < 0 || p->s_M < 0 || p->s_tip < 0 || p->s_handle_tip < 0 ||
      p->eq_latch < 0 || p->eq_grasp < 0) {
    dr_logf(p, DR_ERROR, "MJCF lacks a body/site/equality the plant needs");
    return DR_ERROR;
  }
  if (p->contact) {
    if ((p->j_wl = jid(p, "wheel_left_spin", 1)) < 0 || (p->j_wr = jid(p, "wheel_right_spin", 1)) < 0 ||
        (p->j_fa = jid(p, "finger_a_slide", 1)) < 0 || (p->j_fb = jid(p, "finger_b_slide", 1)) < 0)
      return DR_ERROR;
    p->dof_wl = m->jnt_dofadr[p->j_wl];
    p->dof_wr = m->jnt_dofadr[p->j_wr];
    p->dof_fa = m->jnt_dofadr[p->j_fa];
    p->dof_fb = m->jnt_dofadr[p->j_fb];
    p->b_fa = mj_name2id(m, mjOBJ_BODY, "finger_a");
    p->b_fb = mj_name2id(m, mjOBJ_BODY, "finger_b");
    p->g_pad_a = mj_name2id(m, mjOBJ_GEOM, "finger_a_pad");
    p->g_pad_b = mj_name2id(m, mjOBJ_GEOM, "finger_b_pad");
    p->g_lever = mj_name2id(m, mjOBJ_GEOM, "lever");
    p->g_wheel_l = mj_name2id(m, mjOBJ_GEOM, "wheel_left_tyre");
    p->g_wheel_r = mj_name2id(m, mjOBJ_GEOM, "wheel_right_tyre");
    if (p->g_pad_a < 0 || p->g_pad_b < 0 || p->g_lever < 0 || p->g_wheel_l < 0 || p->g_wheel_r < 0) {
      dr_logf(p, DR_ERROR, "contact MJCF lacks pad/lever/tyre geoms");
      return DR_ERROR;
    }
  }
  return DR_OK;
}

static void apply_tunables(dr_plant* p) {
  mjModel* m = p->m;
  for (int i = 0; i < 5; i++) {
    m->dof_damping[p->dof_arm[i]] = V(friction_viscous);   /* + the smooth Coulomb term, smooth_friction() */
    m->dof_frictionloss[p->dof_arm[i]] = V(friction_stick_slip) != 0.0 ? V(friction_coulomb) : 0.0;
  }
  m->dof_damping[p->dof_door] = V(door_damping);
  m->jnt_stiffness[p->j_door] = V(door_spring);
  m->dof_frictionloss[p->dof_door] = V(door_friction);
  m->dof_damping[p->dof_handle] = V(handle_damping);
  m->jnt_stiffness[p->j_handle] = V(handle_spring);
  if (p->contact) {
    m->jnt_range[2 * p->j_handle] = V(handle_stop_lower);
    m->jnt_range[2 * p->j_handle + 1] = V(handle_stop_upper);
    m->jnt_limited[p->j_door] = V(door_stop) != 0.0;
    /* contact pairs (explicit in the MJCF): sliding friction in both tangent directions */
    for (int i = 0; i < m->npair; i++) {
      int g1 = m->pair_geom1[i], g2 = m->pair_geom2[i];
      double mu = -1.0;
      if (g2 == p->g_lever || g1 == p->g_lever) mu = V(grip_friction);
      else if (g1 == p->g_wheel_l || g2 == p->g_wheel_l || g1 == p->g_wheel_r || g2 == p->g_wheel_r) mu = V(wheel_friction);
      if (mu >= 0.0) m->pair_friction[5 * i] = m->pair_friction[5 * i + 1] = mu;
    }
  }
}

static void unload_model(dr_plant* p) {
  if (p->d) mj_deleteData(p->d);
  if (p->m) mj_deleteModel(p->m);
  p->d = NULL;
  p->m = NULL;
  free(p->tmp1); free(p->tmp2); free(p->jac);
  p->tmp1 = p->tmp2 = p->jac = NULL;
}

static int load_model(dr_plant* p) {
  char path[4200], err[1024] = "";
  int model = (int)V(model), integ = (int)V(integrator);
  if (p->m) return DR_OK;
  if (model != 0 && model != 1) {
    dr_logf(p, DR_ERROR, "parameter model must be 0 (contact) or 1 (ideal), not %d", model);
    return DR_ERROR;
  }
  if (integ < 0 || integ > 2) {
    dr_logf(p, DR_ERROR, "parameter integrator must be 0 (implicitfast), 1 (Euler) or 2 (RK4), not %d", integ);
    return DR_ERROR;
  }
  p->contact = model == 0;
  snprintf(path, sizeof path, "%s%s", p->resources, p->contact ? "door_robot.xml" : "door_robot_ideal.xml");
  p->m = mj_loadXML(path, NULL, err, sizeof err);
  if (!p->m) {
    dr_logf(p, DR_ERROR, "cannot load %s: %s", path, err);
    return DR_ERROR;
  }
  if (p->m->nuserdata < 2) {
    dr_logf(p, DR_ERROR, "%s: the MJCF needs <size nuserdata=\"2\"/>", path);
    return DR_ERROR;
  }
  p->d = mj_makeData(p->m);
  p->tmp1 = (mjtNum*)calloc(p->m->nv, sizeof(mjtNum));
  p->tmp2 = (mjtNum*)calloc(p->m->nv, sizeof(mjtNum));
  p->jac = (mjtNum*)calloc(3 * p->m->nv, sizeof(mjtNum));
  if (lookup(p) != DR_OK) return DR_ERROR;
  p->m->opt.integrator = integ == 0 ? mjINT_IMPLICITFAST : integ == 1 ? mjINT_EULER : mjINT_RK4;
  return DR_OK;
}

dr_plant* dr_new(const char* resources_dir, dr_log_fn log, void* env) {
  dr_plant* p = (dr_plant*)calloc(1, sizeof(dr_plant));
  if (!p) return NULL;
  p->log = log;
  p->log_env = env;
  size_t n = strlen(resources_dir);
  if (n + 2 > sizeof p->resources) {
    free(p);
    return NULL;
  }
  memcpy(p->resources, resources_dir, n + 1);
  if (n && p->resources[n - 1] != '/') strcat(p->resources, "/");
  dr_reset(p);
  dr_instances++;
  return p;
}

void dr_free(dr_plant* p) {
  if (!p) return;
  unload_model(p);
  free(p);
  if (--dr_instances <= 0) {
    dr_instances = 0;
    dr_unhook();
  }
}

int dr_reset(dr_plant* p) {
  for (int i = 0; i < DR_NVARS; i++) p->v[i] = DR_VARS[i].start;
  unload_model(p);
  p->initialized = 0;
  p->outputs_dirty = 1;
  return DR_OK;
}

/* ------------------------------------------------------------------ events */
static void tip_in_handle(dr_plant* p, double out[3]) {
  mjData* d = p->d;
  const mjtNum* R = d->xmat + 9 * p->b_handle;
  double r[3];
  for (int k = 0; k < 3; k++) r[k] = d->site_xpos[3 * p->s_tip + k] - d->xpos[3 * p->b_handle + k];
  for (int k = 0; k < 3; k++) out[k] = R[k] * r[0] + R[3 + k] * r[1] + R[6 + k] * r[2];   /* R^T r */
}

static double tip_to_handle_distance(dr_plant* p) {
  const mjtNum* a = p->d->site_xpos + 3 * p->s_tip;
  const mjtNum* b = p->d->site_xpos + 3 * p->s_handle_tip;
  return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* the ideal model's grasp: a connect equality closed at the current point (Pinocchio's weld) */
static void handle_grasp_ideal(dr_plant* p) {
  mjModel* m = p->m;
  mjData* d = p->d;
  int cmd = p->v[VR_grasp] != 0.0;
  if (!cmd) {
    if (p->grasped) {
      dr_logf(p, DR_OK, "t=%.4f: grasp released", p->time);
      p->n_events += 1;
    }
    p->grasped = 0;
    p->grasp_refused = 0;
    p->refused_logged = 0;
    if (d->eq_active[p->eq_grasp]) p->pos_ready = 0;
    d->eq_active[p->eq_grasp] = 0;
    return;
  }
  if (p->grasped) return;
  mj_kinematics(m, d);
  double dist = tip_to_handle_distance(p);
  if (dist <= V(grasp_tolerance)) {
    tip_in_handle(p, p->anchor_local);
    mjtNum* ed = m->eq_data + mjNEQDATA * p->eq_grasp;
    for (int k = 0; k < 3; k++) { ed[k] = p->anchor_local[k]; ed[3 + k] = 0.0; }
    d->eq_active[p->eq_grasp] = 1;
    p->pos_ready = 0;          /* a new constraint: make the constraints again */
    p->grasped = 1;
    p->grasp_refused = 0;
    dr_logf(p, DR_OK, "t=%.4f: grasp closed (%.2f mm from the handle tip)", p->time, dist * 1e3);
    p->n_events += 1;
  } else {
    if (!p->refused_logged)
      dr_logf(p, DR_WARNING, "t=%.4f: grasp refused: gripper %.1f mm from the handle tip (tolerance %.1f mm)",
              p->time, dist * 1e3, V(grasp_tolerance) * 1e3);
    p->refused_logged = 1;
    p->grasp_refused = 1;
  }
}

/* contact forces of the last solve: gripper on handle (world axes), point, joint torques */
static void collect_contact(dr_plant* p) {
  mjModel* m = p->m;
  mjData* d = p->d;
  double F[3] = {0, 0, 0}, P[3] = {0, 0, 0}, W = 0.0;
  double tau[5] = {0, 0, 0, 0, 0};
  int touch_a = 0, touch_b = 0;
  double Nsum = 0.0;
  if (p->contact) {
    for (int i = 0; i < d->ncon; i++) {
      const mjContact* con = d->contact + i;
      int g1 = con->geom[0], g2 = con->geom[1];
      int pad = -1, lever_second = 0;
      if (g2 == p->g_lever && (g1 == p->g_pad_a || g1 == p->g_pad_b)) { pad = g1; lever_second = 1; }
      else if (g1 == p->g_lever && (g2 == p->g_pad_a || g2 == p->g_pad_b)) { pad = g2; lever_second = 0; }
      if (pad < 0 || con->efc_address < 0 || con->efc_address + con->dim > d->nefc) continue;
      mjtNum f6[6], fw[3];
      mj_contactForce(m, d, i, f6);
      /* contact frame rows: normal (geom1 -> geom2), tangents; f acts on geom2 */
      for (int k = 0; k < 3; k++) fw[k] = con->frame[k] * f6[0] + con->frame[3 + k] * f6[1] + con->frame[6 + k] * f6[2];
      double sg = lever_second ? 1.0 : -1.0;          /* force on the lever */
      double fn = f6[0];
      if (fn > 0) { if (pad == p->g_pad_a) touch_a = 1; else touch_b = 1; }
      Nsum += fn > 0 ? fn : 0.0;
      for (int k = 0; k < 3; k++) {
        F[k] += sg * fw[k];
        P[k] += fabs(fn) * con->pos[k];
      }
      W += fabs(fn);
      /* force on the pad = -force on the lever, at the contact point of the finger body */
      int body = m->geom_bodyid[pad];
      mj_jac(m, d, p->jac, NULL, con->pos, body);
      for (int j = 0; j < 5; j++) {
        int c = p->dof_arm[j];
        for (int k = 0; k < 3; k++) tau[j] += p->jac[k * m->nv + c] * (-sg * fw[k]);
      }
    }
    /* both pads on the lever close the grasp; one pad still touching keeps it (a pad may lift
     * for a moment when the load pushes the lever into the other one) */
    p->pad_contacts = p->grasped ? (touch_a || touch_b) : (touch_a && touch_b);
    p->grasp_contact = touch_a || touch_b;
    p->grip_force = 0.5 * Nsum;   /* the squeeze: half the pads' normal forces (the geared fingers' force) */
  } else if (p->grasped) {
    for (int i = 0; i < d->nefc; i++) {
      if (d->efc_type[i] == mjCNSTR_EQUALITY && d->efc_id[i] == p->eq_grasp && i + 2 < d->nefc) {
        /* connect residual = anchor(handle) - anchor(gripper): the row force acts on the handle */
        for (int k = 0; k < 3; k++) F[k] = d->efc_force[i + k];
        break;
      }
    }
    const mjtNum* tip = d->site_xpos + 3 * p->s_tip;
    mj_jac(m, d, p->jac, NULL, tip, p->b_gripper);
    for (int j = 0; j < 5; j++) {
      int c = p->dof_arm[j];
      for (int k = 0; k < 3; k++) tau[j] += p->jac[k * m->nv + c] * (-F[k]);
    }
  }
  if (!p->contact) {
    p->grasp_contact = p->grasped;
    p->grip_force = 0.0;
  }
  /* door stop (joint limit) and latch (joint equality): their force on the hinge, J^T f */
  {
    double ts = 0.0;
    int nv = m->nv, sparse = mj_isSparse(m), door_row = 0, handle_row = 0;
    for (int i = 0; i < d->nefc; i++) {
      int ty = d->efc_type[i], id = d->efc_id[i];
      if (ty == mjCNSTR_LIMIT_JOINT && id == p->j_handle) handle_row = 1;
      if (!((ty == mjCNSTR_LIMIT_JOINT && id == p->j_door) || (ty == mjCNSTR_EQUALITY && id == p->eq_latch))) continue;
      if (ty == mjCNSTR_LIMIT_JOINT) door_row = 1;
      double J = 0.0;
      if (sparse) {
        int a = d->efc_J_rowadr[i];
        for (int k = 0; k < d->efc_J_rownnz[i]; k++)
          if (d->efc_J_colind[a + k] == p->dof_door) J = d->efc_J[a + k];
      } else {
        J = d->efc_J[i * nv + p->dof_door];
      }
      ts += J * d->efc_force[i];
    }
    p->door_stop_torque = ts;
    /* a stop that engages is an event (the latch and grasp transitions count where they happen;
     * the ideal model's door clamp in after_substep) */
    if (p->contact) {
      /* an arrival at a stop: a limit row appears after the joint was clear of the stop by more
       * than 1 mrad (MuJoCo's limit rows come and go while a joint rests on its stop) */
      double qd_ = d->qpos[p->qp_door], qh = d->qpos[p->qp_handle];
      double lo = m->jnt_range[2 * p->j_handle], hi = m->jnt_range[2 * p->j_handle + 1];
      if (door_row && !p->door_stop_active && !p->latched) {
        p->n_events += 1;
        p->door_stop_active = 1;
      } else if (qd_ > 1e-3) {
        p->door_stop_active = 0;
      }
      if (handle_row && !p->handle_stop_active) {
        p->n_events += 1;
        p->handle_stop_active = 1;
      } else if (qh > lo + 1e-3 && qh < hi - 1e-3) {
        p->handle_stop_active = 0;
      }
    }
  }
  for (int k = 0; k < 3; k++) {
    p->cf_world[k] = F[k];
    p->cf_point[k] = W > 0 ? P[k] / W : 0.0;
  }
  for (int j = 0; j < 5; j++) p->tau_contact[j] = tau[j];
}

static void after_substep(dr_plant* p) {
  mjData* d = p->d;
  double door = d->qpos[p->qp_door], handle = d->qpos[p->qp_handle];
  double thr = V(latch_threshold);
  if (p->latched) {
    if (handle <= -thr) {
      p->latched = 0;
      d->eq_active[p->eq_latch] = 0;
      dr_logf(p, DR_OK, "t=%.4f: latch released (handle %.1f deg)", p->time, handle * 180.0 / M_PI);
      p->n_events += 1;
    }
  } else {
    if (!p->contact && V(door_stop) != 0.0 && (door < 0.0 || (door == 0.0 && d->qvel[p->dof_door] < 0.0))) {
      if (!p->door_stop_active) p->n_events += 1;   /* the door arrives at the stop */
      p->door_stop_active = 1;
      d->qpos[p->qp_door] = 0.0;           /* inelastic stop, as the Pinocchio plant */
      if (d->qvel[p->dof_door] < 0.0) d->qvel[p->dof_door] = 0.0;
      door = 0.0;
    }
    if (!p->contact && door > 1e-3) p->door_stop_active = 0;
    if (V(latch_enabled) != 0.0 && door <= 1e-4 && handle > -thr) {
      p->latched = 1;
      d->eq_active[p->eq_latch] = 1;
      dr_logf(p, DR_OK, "t=%.4f: latch closed", p->time);
      p->n_events += 1;
    }
  }
  if (p->contact) {
    collect_contact(p);
    int cmd = p->v[VR_grasp] != 0.0;
    if (cmd && p->pad_contacts && !p->grasped) {
      mj_kinematics(p->m, d);
      tip_in_handle(p, p->anchor_local);
      p->grasped = 1;
      p->grasp_refused = 0;
      dr_logf(p, DR_OK, "t=%.4f: pads closed on the lever", p->time);
      p->n_events += 1;
    } else if (p->grasped && !p->pad_contacts) {
      /* released, or no pad on the lever for 20 ms (a lost contact, not a bounce) */
      if (!cmd || ++p->lost_steps >= 20) {
        p->grasped = 0;
        p->n_events += 1;
        p->lost_steps = 0;
        if (cmd && !p->slip_logged) {
          dr_logf(p, DR_WARNING, "t=%.4f: the lever slipped out of the pads", p->time);
          p->slip_logged = 1;
        } else if (!cmd) {
          dr_logf(p, DR_OK, "t=%.4f: grasp released", p->time);
        }
      }
    } else {
      p->lost_steps = 0;
    }
    if (!cmd) p->slip_logged = 0;
    /* slip: the path of the tool tip (the point between the pads) relative to the lever while a
     * pad touches it (the positions of this step's forward pass) */
    if (p->grasped && p->grasp_contact) {
      double tl[3];
      tip_in_handle(p, tl);
      if (p->slip_prev_valid) {
        double dx = tl[0] - p->slip_prev[0], dy = tl[1] - p->slip_prev[1], dz = tl[2] - p->slip_prev[2];
        p->grasp_slip += sqrt(dx * dx + dy * dy + dz * dz);
      }
      for (int k = 0; k < 3; k++) p->slip_prev[k] = tl[k];
      p->slip_prev_valid = 1;
    } else {
      p->slip_prev_valid = 0;
    }
    if (cmd && !p->pad_contacts && !p->grasped) {
      /* the fingers closed past the lever's width without touching it: missed */
      double closed = 0.5 * (d->qpos[p->m->jnt_qposadr[p->j_fa]] + d->qpos[p->m->jnt_qposadr[p->j_fb]]);
      if (closed > DR_FINGER_OPEN + 0.5 * DR_LEVER_RADIUS) {
        if (!p->refused_logged) dr_logf(p, DR_WARNING, "t=%.4f: grasp refused: the pads closed on nothing", p->time);
        p->refused_logged = 1;
        p->grasp_refused = 1;
      }
    } else {
      p->grasp_refused = 0;
      if (!cmd) p->refused_logged = 0;
    }
  } else {
    collect_contact(p);
  }
}

/* ------------------------------------------------------------------ outputs */
static int sensor_on(const dr_plant* p) {
  return V(force_sensor_noise) > 0.0 || V(force_sensor_cutoff) > 0.0;
}

/* the force sensor's noise: xorshift64* seeded by splitmix64 of force_sensor_seed, Box-Muller
 * normal deviates (the same statistics as the Pinocchio plant's numpy generator, not its numbers) */
static void rng_seed(dr_plant* p, long long seed) {
  unsigned long long z = (unsigned long long)seed + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  p->rng = (z ^ (z >> 31)) | 1ULL;
  p->rng_has_spare = 0;
}
static double rng_uniform(dr_plant* p) {   /* (0, 1) */
  p->rng ^= p->rng >> 12;
  p->rng ^= p->rng << 25;
  p->rng ^= p->rng >> 27;
  return ((double)((p->rng * 0x2545F4914F6CDD1DULL) >> 11) + 0.5) / 9007199254740992.0;
}
static double rng_normal(dr_plant* p) {
  if (p->rng_has_spare) {
    p->rng_has_spare = 0;
    return p->rng_spare;
  }
  double u = rng_uniform(p), w = rng_uniform(p), r = sqrt(-2.0 * log(u));
  p->rng_spare = r * sin(2.0 * M_PI * w);
  p->rng_has_spare = 1;
  return r * cos(2.0 * M_PI * w);
}

static void refresh_outputs(dr_plant* p);

/* one sample of the force sensor per communication step (as the Pinocchio plant): white noise
 * of std force_sensor_noise, then a first-order low-pass of cut-off force_sensor_cutoff */
static void sensor_sample(dr_plant* p, double h) {
  refresh_outputs(p);
  double x[3];
  for (int k = 0; k < 3; k++) {
    x[k] = p->v[VR_contact_force_1 + k];
    if (V(force_sensor_noise) > 0.0) x[k] += V(force_sensor_noise) * rng_normal(p);
  }
  double fc = V(force_sensor_cutoff);
  double alpha = (!p->cf_meas_valid || fc <= 0.0) ? 1.0 : 1.0 - exp(-2.0 * M_PI * fc * (h > 1e-12 ? h : 1e-12));
  for (int k = 0; k < 3; k++) p->cf_meas[k] += alpha * (x[k] - p->cf_meas[k]);
  p->cf_meas_valid = 1;
  for (int k = 0; k < 3; k++) p->v[VR_contact_force_measured_1 + k] = p->cf_meas[k];
}

static void refresh_outputs(dr_plant* p) {
  if (!p->outputs_dirty) return;
  mjModel* m = p->m;
  mjData* d = p->d;
  double* v = p->v;
  /* the position stage at the end state (kinematics, inertia, collisions): the next step's
   * forward pass reuses it (pos_ready) instead of computing it again */
  mj_fwdPosition(m, d);
  p->pos_ready = 1;
  mj_energyPos(m, d);
  mj_energyVel(m, d);
  for (int i = 0; i < 5; i++) {
    v[VR_q_1 + i] = d->qpos[p->qp_arm[i]];
    v[VR_qd_1 + i] = d->qvel[p->dof_arm[i]];
  }
  double th = d->qpos[p->qp_base_yaw], c = cos(th), s = sin(th);
  double xd = d->qvel[p->dof_base_x], yd = d->qvel[p->dof_base_y];
  v[VR_base_pose_1] = d->qpos[p->qp_base_x];
  v[VR_base_pose_2] = d->qpos[p->qp_base_y];
  v[VR_base_pose_3] = th;
  v[VR_base_vel_1] = c * xd + s * yd;
  v[VR_base_vel_2] = d->qvel[p->dof_base_yaw];
  v[VR_base_lateral_velocity] = -s * xd + c * yd;
  /* gripper in {M} */
  const mjtNum* RM = d->site_xmat + 9 * p->s_M;
  const mjtNum* RG = d->site_xmat + 9 * p->s_tip;
  double r[3], R[9];
  for (int k = 0; k < 3; k++) r[k] = d->site_xpos[3 * p->s_tip + k] - d->site_xpos[3 * p->s_M + k];
  for (int k = 0; k < 3; k++) v[VR_ee_pos_1 + k] = RM[k] * r[0] + RM[3 + k] * r[1] + RM[6 + k] * r[2];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      R[3 * i + j] = RM[i] * RG[j] + RM[3 + i] * RG[3 + j] + RM[6 + i] * RG[6 + j];   /* RM^T RG */
  double cz = R[8] > 1 ? 1 : R[8] < -1 ? -1 : R[8];
  double sb = hypot(R[2], R[5]);
  if (sb > 1e-12) {
    v[VR_ee_euler_1] = atan2(R[5], R[2]);
    v[VR_ee_euler_2] = atan2(sb, cz);
    v[VR_ee_euler_3] = atan2(R[7], -R[6]);
  } else {
    v[VR_ee_euler_1] = 0.0;
    v[VR_ee_euler_2] = atan2(sb, cz);
    v[VR_ee_euler_3] = cz > 0 ? atan2(R[3], R[0]) : atan2(-R[3], -R[0]);
  }
  /* contact force in the door frame: radial (hinge -> grasp point), tangential (opening), vertical */
  int holding = p->contact ? (p->cf_world[0] != 0 || p->cf_world[1] != 0 || p->cf_world[2] != 0) : p->grasped;
  double pa[3] = {0, 0, 0};
  if (p->grasped || holding) {
    const mjtNum* R2 = d->xmat + 9 * p->b_handle;
    const mjtNum* x = d->xpos + 3 * p->b_handle;
    const double* a = p->anchor_local;
    for (int k = 0; k < 3; k++) pa[k] = x[k] + R2[3 * k] * a[0] + R2[3 * k + 1] * a[1] + R2[3 * k + 2] * a[2];
  }
  if (holding) {
    double hx = p->hinge_xy[0], hy = p->hinge_xy[1];
    double px = p->contact ? p->cf_point[0] : pa[0], py = p->contact ? p->cf_point[1] : pa[1];
    double r0 = px - hx, r1 = py - hy, nr = hypot(r0, r1);
    double er0 = nr > 0 ? r0 / nr : 1.0, er1 = nr > 0 ? r1 / nr : 0.0;
    const double* F = p->cf_world;
    v[VR_contact_force_1] = F[0] * er0 + F[1] * er1;
    v[VR_contact_force_2] = F[0] * er1 - F[1] * er0;
    v[VR_contact_force_3] = F[2];
    v[VR_contact_force_norm] = sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
    for (int j = 0; j < 5; j++) v[VR_tau_contact_1 + j] = p->tau_contact[j];
  } else {
    v[VR_contact_force_1] = v[VR_contact_force_2] = v[VR_contact_force_3] = v[VR_contact_force_norm] = 0.0;
    for (int j = 0; j < 5; j++) v[VR_tau_contact_1 + j] = 0.0;
  }
  if (p->grasped) {
    const mjtNum* tip = d->site_xpos + 3 * p->s_tip;
    v[VR_constraint_residual] = sqrt((tip[0] - pa[0]) * (tip[0] - pa[0]) + (tip[1] - pa[1]) * (tip[1] - pa[1]) +
                                     (tip[2] - pa[2]) * (tip[2] - pa[2]));
  } else {
    v[VR_constraint_residual] = 0.0;
  }
  v[VR_handle_angle] = d->qpos[p->qp_handle];
  v[VR_door_angle] = d->qpos[p->qp_door];
  v[VR_latch_closed] = p->latched;
  v[VR_grasped] = p->grasped;
  v[VR_grasp_refused] = p->grasp_refused;
  /* MuJoCo's energy: kinetic + gravity + joint springs (the door closer and handle preload are
   * constant torques: their potentials are added as in the Pinocchio plant) */
  v[VR_energy] = d->energy[0] + d->energy[1] + V(door_closer_preload) * d->qpos[p->qp_door] -
                 V(handle_preload) * d->qpos[p->qp_handle];
  v[VR_handle_reaction] = p->lever > 0 ? (-V(handle_spring) * d->qpos[p->qp_handle] + V(handle_preload)) / p->lever : 0.0;
  v[VR_grip_force] = p->grip_force;
  v[VR_grasp_slip] = p->grasp_slip;
  v[VR_door_stop_torque] = p->door_stop_torque;
  v[VR_hybrid_events] = p->n_events;
  v[VR_grasp_contact] = p->grasp_contact;
  if (!sensor_on(p))
    for (int k = 0; k < 3; k++) v[VR_contact_force_measured_1 + k] = v[VR_contact_force_1 + k];
  else
    for (int k = 0; k < 3; k++) v[VR_contact_force_measured_1 + k] = p->cf_meas[k];
  p->outputs_dirty = 0;
}

/* grasp0 in the contact model: close the fingers on the lever before t0 with everything else held
 * still (50 ms of finger motion only), so that the run starts with the pads pressed on the lever at
 * the grip force instead of a closing transient while the handle spring already pushes */
static void settle_grasp(dr_plant* p) {
  mjModel* m = p->m;
  mjData* d = p->d;
  int nq = m->nq, nv = m->nv;
  mjtNum* q0 = (mjtNum*)malloc(sizeof(mjtNum) * nq);
  mjtNum* v0 = (mjtNum*)malloc(sizeof(mjtNum) * nv);
  int qa = m->jnt_qposadr[p->j_fa], qb = m->jnt_qposadr[p->j_fb];
  double t0 = d->time;
  mju_copy(q0, d->qpos, nq);
  mju_copy(v0, d->qvel, nv);
  d->qpos[qa] = d->qpos[qb] = DR_FINGER_OPEN;
  for (int k = 0; k < 50; k++) {
    mj_step(m, d);
    double a = d->qpos[qa], b = d->qpos[qb], va = d->qvel[p->dof_fa], vb = d->qvel[p->dof_fb];
    mju_copy(d->qpos, q0, nq);
    mju_copy(d->qvel, v0, nv);
    d->qpos[qa] = a; d->qpos[qb] = b; d->qvel[p->dof_fa] = va; d->qvel[p->dof_fb] = vb;
  }
  d->qvel[p->dof_fa] = d->qvel[p->dof_fb] = 0.0;
  d->time = t0;
  free(q0);
  free(v0);
  mj_forward(m, d);
}

/* friction_smooth (without stick-slip): the Coulomb term cc tanh(qd/vs) as a joint damping c qd with
 * the secant c = cc tanh(|qd|/vs)/|qd| at the start of the step, so that the implicit integrators
 * treat it implicitly (no chatter on the light wrist at 1 ms, no constraint rows) */
static void smooth_friction(dr_plant* p) {
  if (V(friction_stick_slip) != 0.0 || V(friction_smooth) == 0.0) return;
  double cc = V(friction_coulomb), vs = V(friction_smooth_velocity);
  for (int i = 0; i < 5; i++) {
    int k = p->dof_arm[i];
    double a = fabs(p->d->qvel[k]);
    double c = vs > 0.0 ? (a > 1e-9 * vs ? cc * tanh(a / vs) / a : cc / vs) : 0.0;
    p->m->dof_damping[k] = V(friction_viscous) + c;
  }
}

/* ------------------------------------------------------------------ public */
static int initialize_state(dr_plant* p, double t0) {
  if (load_model(p) != DR_OK) return DR_ERROR;
  mjModel* m = p->m;
  mjData* d = p->d;
  mj_resetData(m, d);
  p->pos_ready = 0;
  p->tunables_dirty = 0;
  d->userdata[0] = (mjtNum)DR_MAGIC;
  memcpy(&d->userdata[1], &p, sizeof p);
  apply_tunables(p);
  d->time = t0;
  p->time = t0;
  double th = V(base_heading0);
  d->qpos[p->qp_base_x] = V(base_x0);
  d->qpos[p->qp_base_y] = V(base_y0);
  d->qpos[p->qp_base_yaw] = th;
  d->qvel[p->dof_base_x] = V(base_v0) * cos(th);
  d->qvel[p->dof_base_y] = V(base_v0) * sin(th);
  d->qvel[p->dof_base_yaw] = V(base_omega0);
  for (int i = 0; i < 5; i++) {
    d->qpos[p->qp_arm[i]] = p->v[VR_P_q0_1 + i];
    d->qvel[p->dof_arm[i]] = p->v[VR_P_qd0_1 + i];
  }
  d->qpos[p->qp_door] = V(door_angle0);
  d->qpos[p->qp_handle] = V(handle_angle0);
  p->latched = V(latch_enabled) != 0.0 && V(door_angle0) <= 0.0 && V(handle_angle0) > -V(latch_threshold);
  if (p->latched) {
    d->qpos[p->qp_door] = 0.0;
    d->qvel[p->dof_door] = 0.0;
  }
  d->eq_active[p->eq_latch] = p->latched;
  d->eq_active[p->eq_grasp] = 0;
  p->grasped = p->grasp_refused = p->refused_logged = p->lost_steps = p->slip_logged = 0;
  p->anchor_local[0] = p->anchor_local[1] = p->anchor_local[2] = 0.0;
  p->grasp_slip = 0.0;
  p->slip_prev_valid = 0;
  p->n_events = 0.0;
  p->door_stop_active = V(door_angle0) <= 1e-3;   /* resting on the stop: no arrival */
  p->handle_stop_active = 0;
  p->grip_force = 0.0;
  p->grasp_contact = 0;
  p->door_stop_torque = 0.0;
  p->cf_meas[0] = p->cf_meas[1] = p->cf_meas[2] = 0.0;
  p->cf_meas_valid = 0;
  rng_seed(p, (long long)V(force_sensor_seed));
  for (int k = 0; k < 3; k++) p->cf_world[k] = p->cf_point[k] = 0.0;
  if (V(grasp0) != 0.0) p->v[VR_grasp] = 1.0;
  if (!p->contact) handle_grasp_ideal(p);
  mj_forward(m, d);
  if (p->contact && p->v[VR_grasp] != 0.0) settle_grasp(p);
  after_substep(p);
  p->badqacc0 = d->warning[mjWARN_BADQACC].number;
  p->outputs_dirty = 1;
  refresh_outputs(p);
  if (sensor_on(p)) sensor_sample(p, 0.0);
  return DR_OK;
}

int dr_initialize(dr_plant* p, double t0) {
  GUARD_BEGIN(p)
  int rc = initialize_state(p, t0);
  GUARD_END()
  if (rc == DR_OK) p->initialized = 1;
  return rc;
}

static int preview(dr_plant* p) {
  /* outputs asked for during initialisation: the start state from the current parameters */
  int rc = dr_initialize(p, p->time);
  p->initialized = 0;
  return rc;
}

int dr_do_step(dr_plant* p, double t, double h) {
  if (!p->initialized) {
    dr_logf(p, DR_ERROR, "doStep before initialisation");
    return DR_ERROR;
  }
  if (!(h > 0.0)) {
    dr_logf(p, DR_ERROR, "doStep: step size %g must be > 0", h);
    return DR_ERROR;
  }
  mjModel* m = p->m;
  mjData* d = p->d;
  double sub = V(substep);
  if (!(sub > 0.0)) sub = h;
  int n = (int)ceil(h / sub - 1e-9);
  if (n < 1) n = 1;
  double dt = h / n;
  GUARD_BEGIN(p)
  if (p->tunables_dirty) {            /* limits, friction, springs: the position stage changes */
    apply_tunables(p);
    p->tunables_dirty = 0;
    p->pos_ready = 0;
  }
  if (m->opt.timestep != dt) p->pos_ready = 0;
  m->opt.timestep = dt;
  d->time = t;
  p->time = t;
  if (!p->contact) handle_grasp_ideal(p);
  for (int k = 0; k < n; k++) {
    /* mj_step, with the position stage skipped when the outputs already computed it here */
    mj_checkPos(m, d);
    mj_checkVel(m, d);
    smooth_friction(p);
    if (p->pos_ready && k == 0) mj_forwardSkip(m, d, mjSTAGE_POS, 0);
    else mj_forward(m, d);
    p->pos_ready = 0;
    mj_checkAcc(m, d);
    if (m->opt.integrator == mjINT_RK4) mj_RungeKutta(m, d, 4);
    else if (m->opt.integrator == mjINT_EULER) mj_Euler(m, d);
    else mj_implicit(m, d);
    p->time = t + (k + 1) * dt;
    d->time = p->time;
    after_substep(p);
  }
  p->outputs_dirty = 1;
  if (sensor_on(p)) sensor_sample(p, h);   /* the sensor samples every step (outputs computed now) */
  GUARD_END()
  if (d->warning[mjWARN_BADQACC].number != p->badqacc0) {
    dr_logf(p, DR_ERROR, "doStep at t=%g: MuJoCo reported a bad acceleration (unstable or singular)", t);
    p->badqacc0 = d->warning[mjWARN_BADQACC].number;
    return DR_ERROR;
  }
  for (int i = 0; i < m->nq; i++)
    if (!isfinite(d->qpos[i])) {
      dr_logf(p, DR_ERROR, "doStep at t=%g: non-finite state", t);
      return DR_ERROR;
    }
  for (int i = 0; i < m->nv; i++)
    if (!isfinite(d->qvel[i])) {
      dr_logf(p, DR_ERROR, "doStep at t=%g: non-finite state", t);
      return DR_ERROR;
    }
  return DR_OK;
}

static int check_vr(dr_plant* p, unsigned vr, int kind) {
  if (vr >= DR_NVARS) {
    dr_logf(p, DR_ERROR, "unknown value reference %u", vr);
    return DR_ERROR;
  }
  if (DR_VARS[vr].kind != kind) {
    dr_logf(p, DR_ERROR, "value reference %u (%s) has another type", vr, DR_VARS[vr].name);
    return DR_ERROR;
  }
  return DR_OK;
}

static int check_set(dr_plant* p, unsigned vr) {
  const dr_var_t* var = &DR_VARS[vr];
  if (var->causality == 1) {
    dr_logf(p, DR_ERROR, "%s is an output and cannot be set", var->name);
    return DR_ERROR;
  }
  if (var->causality == 2 && !var->tunable && p->initialized) {
    dr_logf(p, DR_ERROR, "parameter %s is fixed after initialisation", var->name);
    return DR_ERROR;
  }
  return DR_OK;
}

static int fetch(dr_plant* p, unsigned vr) {
  if (DR_VARS[vr].causality == 1 && p->outputs_dirty) {
    if (!p->initialized) return preview(p);
    GUARD_BEGIN(p)
    refresh_outputs(p);
    GUARD_END()
  }
  return DR_OK;
}

int dr_set_real(dr_plant* p, unsigned vr, double value) {
  if (check_vr(p, vr, 0) || check_set(p, vr)) return DR_ERROR;
  if (DR_VARS[vr].causality == 2 && p->v[vr] != value) p->tunables_dirty = 1;
  p->v[vr] = value;
  if (!p->initialized) p->outputs_dirty = 1;
  return DR_OK;
}

int dr_get_real(dr_plant* p, unsigned vr, double* value) {
  if (check_vr(p, vr, 0) || fetch(p, vr)) return DR_ERROR;
  *value = p->v[vr];
  return DR_OK;
}

int dr_set_bool(dr_plant* p, unsigned vr, int value) {
  if (check_vr(p, vr, 1) || check_set(p, vr)) return DR_ERROR;
  if (DR_VARS[vr].causality == 2) p->tunables_dirty = 1;
  p->v[vr] = value ? 1.0 : 0.0;
  if (!p->initialized) p->outputs_dirty = 1;
  return DR_OK;
}

int dr_get_bool(dr_plant* p, unsigned vr, int* value) {
  if (check_vr(p, vr, 1) || fetch(p, vr)) return DR_ERROR;
  *value = p->v[vr] != 0.0;
  return DR_OK;
}

int dr_set_int(dr_plant* p, unsigned vr, int value) {
  if (check_vr(p, vr, 3) || check_set(p, vr)) return DR_ERROR;
  if ((vr == VR_P_model || vr == VR_P_integrator) && p->v[vr] != (double)value) unload_model(p);  /* reload */
  p->v[vr] = (double)value;
  p->outputs_dirty = 1;
  return DR_OK;
}

int dr_get_int(dr_plant* p, unsigned vr, int* value) {
  if (check_vr(p, vr, 3)) return DR_ERROR;
  *value = (int)p->v[vr];
  return DR_OK;
}
