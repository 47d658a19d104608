/* Door-and-robot plant on MuJoCo: the FMI-independent core shared by the FMI 2.0 and 3.0 entry
 * points (dr_fmi2.c, dr_fmi3.c). No Python anywhere; links only libmujoco. */
#ifndef DR_CORE_H
#define DR_CORE_H

#include <mujoco/mujoco.h>
#include "dr_vars.h"

#define DR_OK 0
#define DR_WARNING 1
#define DR_ERROR 3

typedef void (*dr_log_fn)(void* env, int status, const char* category, const char* msg);

typedef struct dr_plant {
  mjModel* m;
  mjData* d;
  double v[DR_NVARS];          /* every variable by value reference (booleans 0/1) */
  char resources[4096];        /* folder of the MJCF files, with a trailing '/' */
  int contact;                 /* 1: contact model, 0: ideal model */
  int initialized;
  int latched, grasped, grasp_refused, refused_logged, grasp_prev, lost_steps, slip_logged;
  double anchor_local[3];      /* grasp point in the handle frame */
  double time;
  int outputs_dirty;
  int tunables_dirty;
  int pos_ready;               /* d holds the position stage of the current state */
  int badqacc0;
  /* ids */
  int j_base_x, j_base_y, j_base_z, j_base_yaw, j_arm[5], j_door, j_handle, j_wl, j_wr, j_fa, j_fb;
  int dof_base_x, dof_base_y, dof_base_yaw, dof_arm[5], dof_door, dof_handle, dof_wl, dof_wr, dof_fa, dof_fb;
  int qp_base_x, qp_base_y, qp_base_z, qp_base_yaw, qp_arm[5], qp_door, qp_handle;
  int b_handle, b_gripper, b_fa, b_fb;
  int s_M, s_tip, s_handle_tip;
  int g_pad_a, g_pad_b, g_lever, g_wheel_l, g_wheel_r;
  int eq_latch, eq_grasp;
  double hinge_xy[2];          /* door hinge axis in the world (from the MJCF) */
  double cf_world[3];          /* gripper force on the handle, world axes (last solve) */
  double cf_point[3];
  double tau_contact[5];
  int pad_contacts;
  /* study outputs (same names as the Pinocchio plant's) */
  double lever;                /* spindle -> grasp point (the handle_tip site) */
  double grip_force;           /* contact model: mean normal force of the two pads on the lever */
  int grasp_contact;           /* contact model: a pad touches the lever; ideal: the weld is closed */
  double grasp_slip;           /* path of the tool tip relative to the lever while touching */
  double slip_prev[3];
  int slip_prev_valid;
  double door_stop_torque;     /* generalised force of the door stop / latch rows on the hinge */
  double n_events;             /* latch, grasp and stop transitions so far */
  int door_stop_active, handle_stop_active;
  double cf_meas[3];           /* force-sensor state */
  int cf_meas_valid;
  unsigned long long rng;
  double rng_spare;
  int rng_has_spare;
  /* scratch */
  mjtNum* tmp1; mjtNum* tmp2; mjtNum* jac;
  dr_log_fn log;
  void* log_env;
  int debug;
} dr_plant;

dr_plant* dr_new(const char* resources_dir, dr_log_fn log, void* env);
void dr_free(dr_plant* p);
int dr_reset(dr_plant* p);                 /* back to the start values (before initialisation) */
int dr_initialize(dr_plant* p, double t0); /* exit initialisation: build the state */
int dr_do_step(dr_plant* p, double t, double h);
int dr_set_real(dr_plant* p, unsigned vr, double value);
int dr_get_real(dr_plant* p, unsigned vr, double* value);
int dr_set_bool(dr_plant* p, unsigned vr, int value);
int dr_get_bool(dr_plant* p, unsigned vr, int* value);
int dr_set_int(dr_plant* p, unsigned vr, int value);
int dr_get_int(dr_plant* p, unsigned vr, int* value);
void dr_logf(dr_plant* p, int status, const char* fmt, ...);

#endif
