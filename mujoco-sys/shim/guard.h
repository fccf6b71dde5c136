// mctspo's guard around MuJoCo 2.2.2's fatal errors and warnings.
//
// MuJoCo's default error handler prints "Press Enter to exit", waits on stdin, exits the
// process and appends to MUJOCO_LOG.TXT; its default warning handler also writes that
// file. mjg_install() replaces both handlers (once, process-wide). Each mjg_* call below
// arms a thread-local setjmp buffer around the MuJoCo call, so a fatal error raised
// inside returns an error code instead; the message is then in mjg_last_error().
// A fatal error outside an armed call prints the message and aborts.
#ifndef MCTSPO_MJ_GUARD_H
#define MCTSPO_MJ_GUARD_H

#include <mujoco/mujoco.h>

// Installs the error and warning handlers. Returns mj_version(). Idempotent.
int mjg_install(void);

// The message of the last fatal error caught on this thread ("" if none).
const char* mjg_last_error(void);

// The last warning MuJoCo raised on this thread, and how many it raised so far.
const char* mjg_last_warning(void);
unsigned long long mjg_warning_count(void);

// Each returns 0 on success and 1 when MuJoCo raised a fatal error. After a fatal error
// inside a call that has an mjData, that mjData has been reset (mj_resetData), because
// MuJoCo leaves its stack mark dirty.
int mjg_step(const mjModel* m, mjData* d, int n);
int mjg_forward(const mjModel* m, mjData* d);
int mjg_step1(const mjModel* m, mjData* d);
int mjg_reset_data(const mjModel* m, mjData* d);
// One frame-skipped step of a controller that reads the state after the step:
// mj_step2, then n-1 mj_step, then mj_step1, so the position- and velocity-dependent
// quantities (xipos, xquat, cvel, contacts) describe the state after the step. With the
// Euler integrator this equals n mj_step calls exactly (MuJoCo documents mj_step as
// mj_step1 followed by mj_step2). The first call after a reset needs mjg_step1 first.
int mjg_step_split(const mjModel* m, mjData* d, int n);
// On success *out is the new mjData; on failure *out is NULL.
int mjg_make_data(const mjModel* m, mjData** out);

// On success *out is a copy of src (mj_copyModel); on failure *out is NULL.
int mjg_copy_model(const mjModel* src, mjModel** out);
// Copies the whole state of src into dest (mj_copyData); both of model m.
int mjg_copy_data(const mjModel* m, mjData* dest, const mjData* src);

// Rendering (MuJoCo's mjv_/mjr_ API). A current OpenGL context is the caller's part.
// mjr_makeContext with mjr_defaultContext first; on failure the half-made context is
// freed again (mjr_freeContext), so con is as after mjr_defaultContext.
int mjg_make_render_context(const mjModel* m, mjrContext* con, int fontscale);
// mjv_makeScene with mjv_defaultScene first; on failure the scene is freed again.
int mjg_make_scene(const mjModel* m, mjvScene* scn, int maxgeom);
// mjv_updateScene of all categories.
int mjg_update_scene(const mjModel* m, mjData* d, const mjvOption* opt,
                     const mjvPerturb* pert, mjvCamera* cam, mjvScene* scn);
// mjr_setBuffer(mjFB_OFFSCREEN), mjr_render of scn into the viewport, then
// mjr_readPixels of its RGB bytes (rows bottom up) into rgb (3 x width x height bytes).
int mjg_render_offscreen(mjvScene* scn, mjrContext* con, mjrRect viewport, unsigned char* rgb);

#endif
