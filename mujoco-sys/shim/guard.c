// See guard.h. setjmp/longjmp must live in C: a Rust function cannot return twice.
#include "guard.h"

#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

// The armed jump buffer of this thread (NULL when no guarded call is running).
static _Thread_local jmp_buf* tl_armed = NULL;
static _Thread_local char tl_error[1024];
static _Thread_local char tl_warning[1024];
static _Thread_local unsigned long long tl_warning_count = 0;

static void copy_message(char* dst, size_t size, const char* msg) {
  if (!msg) msg = "(no message)";
  snprintf(dst, size, "%s", msg);
}

static void on_error(const char* msg) {
  jmp_buf* armed = tl_armed;
  if (armed) {
    copy_message(tl_error, sizeof tl_error, msg);
    tl_armed = NULL;
    longjmp(*armed, 1);
  }
  // Not inside a guarded call: returning would let MuJoCo carry on in a broken state.
  fprintf(stderr, "mctspo: MuJoCo fatal error outside a guarded call: %s\n",
          msg ? msg : "(no message)");
  fflush(stderr);
  abort();
}

static void on_warning(const char* msg) {
  copy_message(tl_warning, sizeof tl_warning, msg);
  tl_warning_count++;
}

int mjg_install(void) {
  mju_user_error = on_error;
  mju_user_warning = on_warning;
  return mj_version();
}

const char* mjg_last_error(void) { return tl_error; }
const char* mjg_last_warning(void) { return tl_warning; }
unsigned long long mjg_warning_count(void) { return tl_warning_count; }

// The body of every guarded call: arm, run STMT, disarm. On a longjmp the saved outer
// buffer (if a guarded call was somehow nested) is restored and ON_ERROR runs.
#define GUARDED(STMT, ON_ERROR)          \
  do {                                   \
    jmp_buf jb;                          \
    jmp_buf* volatile outer = tl_armed;  \
    if (setjmp(jb) != 0) {               \
      tl_armed = outer;                  \
      ON_ERROR;                          \
      return 1;                          \
    }                                    \
    tl_error[0] = '\0';                  \
    tl_armed = &jb;                      \
    STMT;                                \
    tl_armed = outer;                    \
    return 0;                            \
  } while (0)

int mjg_step(const mjModel* m, mjData* d, int n) {
  GUARDED(for (int i = 0; i < n; i++) mj_step(m, d), mj_resetData(m, d));
}

int mjg_forward(const mjModel* m, mjData* d) {
  GUARDED(mj_forward(m, d), mj_resetData(m, d));
}

int mjg_step1(const mjModel* m, mjData* d) {
  GUARDED(mj_step1(m, d), mj_resetData(m, d));
}

int mjg_reset_data(const mjModel* m, mjData* d) {
  GUARDED(mj_resetData(m, d), mj_resetData(m, d));
}

int mjg_step_split(const mjModel* m, mjData* d, int n) {
  GUARDED(
      {
        mj_step2(m, d);
        for (int i = 1; i < n; i++) mj_step(m, d);
        mj_step1(m, d);
      },
      mj_resetData(m, d));
}

int mjg_make_data(const mjModel* m, mjData** out) {
  *out = NULL;
  GUARDED(*out = mj_makeData(m), (void)0);
}

int mjg_copy_model(const mjModel* src, mjModel** out) {
  *out = NULL;
  GUARDED(*out = mj_copyModel(NULL, src), (void)0);
}

int mjg_copy_data(const mjModel* m, mjData* dest, const mjData* src) {
  GUARDED(mj_copyData(dest, m, src), mj_resetData(m, dest));
}

int mjg_make_render_context(const mjModel* m, mjrContext* con, int fontscale) {
  mjr_defaultContext(con);
  GUARDED(mjr_makeContext(m, con, fontscale), mjr_freeContext(con));
}

int mjg_make_scene(const mjModel* m, mjvScene* scn, int maxgeom) {
  mjv_defaultScene(scn);
  GUARDED(mjv_makeScene(m, scn, maxgeom), mjv_freeScene(scn));
}

int mjg_update_scene(const mjModel* m, mjData* d, const mjvOption* opt,
                     const mjvPerturb* pert, mjvCamera* cam, mjvScene* scn) {
  GUARDED(mjv_updateScene(m, d, opt, pert, cam, mjCAT_ALL, scn), (void)0);
}

int mjg_render_offscreen(mjvScene* scn, mjrContext* con, mjrRect viewport, unsigned char* rgb) {
  GUARDED(
      {
        mjr_setBuffer(mjFB_OFFSCREEN, con);
        mjr_render(viewport, scn, con);
        mjr_readPixels(rgb, NULL, viewport, con);
      },
      (void)0);
}
