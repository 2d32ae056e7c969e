/* Per-call times of FMI 3.0 co-simulation binaries through dlopen, and the closed loop of the
   project's three FMUs with a bare C master; run by scripts/bench.py (which builds it with cc -O2,
   reads the tokens and value references from the modelDescription.xml files and passes them on).

     timing calls LIB TOKEN N IN_VR OUT_VR
         fmi3DoStep (h = 1 ms, inputs held), one fmi3SetFloat64 and one fmi3GetFloat64, each N
         times; prints "doStep NS set1 NS get1 NS".
     timing loop STEPS NOISE_VR INTEGRATOR_VR INTEGRATOR
                 CTRL_LIB CTRL_TOKEN REFSRC_VR X_REF DX DDX DDDX Y_IN U_OUT
                 PLANT_LIB PLANT_TOKEN U_IN Y_OUT
                 REF_LIB REF_TOKEN X DX DDX DDDX
         STEPS samples of the closed loop in the docs' order (controller, plant, reference; h =
         1 ms; the controller with supplied reference derivatives, the plant with measurement
         noise and the integrator item INTEGRATOR); prints the wall time per step of each FMU's
         doStep, of the whole loop, and the plant's final x. Each doStep is timed between two
         clock reads, so each of its times holds the clock's own cost once (the end of one read
         and the start of the next: tens of ns on a virtual machine, a large share of the
         controller's step); the loop also times an empty pair of reads at every step and
         prints it ("timer"), for the caller to subtract. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *I;
typedef int S;
typedef I (*inst_t)(const char *, const char *, const char *, bool, bool, bool, bool, const uint32_t *, size_t,
                    void *, void *, void *);
typedef S (*enter_t)(I, bool, double, double, bool, double);
typedef S (*exit_t)(I);
typedef void (*free_t)(I);
typedef S (*setf_t)(I, const uint32_t *, size_t, const double *, size_t);
typedef S (*getf_t)(I, const uint32_t *, size_t, double *, size_t);
typedef S (*seti_t)(I, const uint32_t *, size_t, const int64_t *, size_t);
typedef S (*setb_t)(I, const uint32_t *, size_t, const bool *, size_t);
typedef S (*step_t)(I, double, double, bool, bool *, bool *, bool *, double *);

typedef struct {
  inst_t inst;
  enter_t enter;
  exit_t exit;
  free_t free;
  setf_t setf;
  getf_t getf;
  seti_t seti;
  setb_t setb;
  step_t step;
  I i;
} Fmu;

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void *sym(void *h, const char *name) {
  void *p = dlsym(h, name);
  if (!p) {
    fprintf(stderr, "missing %s\n", name);
    exit(2);
  }
  return p;
}

static Fmu open_fmu(const char *lib, const char *token, const char *name) {
  void *h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    fprintf(stderr, "%s\n", dlerror());
    exit(2);
  }
  Fmu f;
  f.inst = sym(h, "fmi3InstantiateCoSimulation");
  f.enter = sym(h, "fmi3EnterInitializationMode");
  f.exit = sym(h, "fmi3ExitInitializationMode");
  f.free = sym(h, "fmi3FreeInstance");
  f.setf = sym(h, "fmi3SetFloat64");
  f.getf = sym(h, "fmi3GetFloat64");
  f.seti = sym(h, "fmi3SetInt64");
  f.setb = sym(h, "fmi3SetBoolean");
  f.step = sym(h, "fmi3DoStep");
  f.i = f.inst(name, token, "/tmp/", false, false, false, false, NULL, 0, NULL, NULL, NULL);
  if (!f.i) {
    fprintf(stderr, "%s: instantiation failed\n", lib);
    exit(2);
  }
  return f;
}

static void check(S s, const char *what) {
  if (s != 0) {
    fprintf(stderr, "%s returned %d\n", what, s);
    exit(3);
  }
}

static int calls(char **v) {
  Fmu f = open_fmu(v[0], v[1], "bench");
  long n = atol(v[2]);
  uint32_t in = (uint32_t)atol(v[3]), out = (uint32_t)atol(v[4]);
  check(f.enter(f.i, false, 0, 0, false, 0), "enter");
  check(f.exit(f.i), "exit");
  bool a, b, e;
  double last, y = 0, t = 0, x = 0.01, h = 1e-3, t0;
  t0 = now();
  for (long k = 0; k < n; k++) {
    f.step(f.i, t, h, true, &a, &b, &e, &last);
    t += h;
  }
  double ds = (now() - t0) / n * 1e9;
  t0 = now();
  for (long k = 0; k < n; k++) f.setf(f.i, &in, 1, &x, 1);
  double ss = (now() - t0) / n * 1e9;
  t0 = now();
  for (long k = 0; k < n; k++) f.getf(f.i, &out, 1, &y, 1);
  double gs = (now() - t0) / n * 1e9;
  printf("doStep %.2f set1 %.2f get1 %.2f\n", ds, ss, gs);
  f.free(f.i);
  return 0;
}

static int loop(char **v) {
  long steps = atol(v[0]);
  uint32_t noise_vr = atol(v[1]), integrator_vr = atol(v[2]);
  int64_t integrator = atol(v[3]);
  char **c = v + 4, **p = v + 13, **r = v + 17;
  Fmu ctrl = open_fmu(c[0], c[1], "controller");
  Fmu plant = open_fmu(p[0], p[1], "plant");
  Fmu ref = open_fmu(r[0], r[1], "reference");
  uint32_t refsrc = atol(c[2]), c_in[5], c_u = atol(c[8]);
  for (int k = 0; k < 5; k++) c_in[k] = atol(c[3 + k]);
  uint32_t p_u = atol(p[2]), p_y = atol(p[3]), r_out[4];
  for (int k = 0; k < 4; k++) r_out[k] = atol(r[2 + k]);
  int64_t supplied = 2;
  bool on = true;
  check(ctrl.seti(ctrl.i, &refsrc, 1, &supplied, 1), "referenceSource");
  check(plant.setb(plant.i, &noise_vr, 1, &on, 1), "noiseEnabled");
  check(plant.seti(plant.i, &integrator_vr, 1, &integrator, 1), "integrator");
  Fmu *all[3] = {&ctrl, &plant, &ref};
  for (int k = 0; k < 3; k++) {
    check(all[k]->enter(all[k]->i, false, 0, 0, false, 0), "enter");
    check(all[k]->exit(all[k]->i), "exit");
  }
  bool a, b, e;
  double last, in[5], u, h = 1e-3, tc = 0, tp = 0, tr = 0, tz = 0, t0, t1, start = now();
  for (long k = 0; k < steps; k++) {
    double t = k * h;
    ref.getf(ref.i, r_out, 4, in, 4);
    plant.getf(plant.i, &p_y, 1, in + 4, 1);
    ctrl.setf(ctrl.i, c_in, 5, in, 5);
    t0 = now();
    check(ctrl.step(ctrl.i, t, h, true, &a, &b, &e, &last), "controller doStep");
    t1 = now();
    tc += t1 - t0;
    ctrl.getf(ctrl.i, &c_u, 1, &u, 1);
    plant.setf(plant.i, &p_u, 1, &u, 1);
    t0 = now();
    check(plant.step(plant.i, t, h, true, &a, &b, &e, &last), "plant doStep");
    t1 = now();
    tp += t1 - t0;
    check(ref.step(ref.i, t, h, true, &a, &b, &e, &last), "reference doStep");
    t0 = now();
    tr += t0 - t1;
    tz += now() - t0; /* the clock's own cost, as it sits in each doStep's interval */
  }
  double total = now() - start, x;
  plant.getf(plant.i, &p_y, 1, &x, 1);
  printf("controller %.2f plant %.2f reference %.2f timer %.2f loop %.2f y_end %.9f\n", tc / steps * 1e9,
         tp / steps * 1e9, tr / steps * 1e9, tz / steps * 1e9, total / steps * 1e9, x);
  for (int k = 0; k < 3; k++) all[k]->free(all[k]->i);
  return 0;
}

int main(int argc, char **argv) {
  if (argc > 6 && strcmp(argv[1], "calls") == 0) return calls(argv + 2);
  if (argc == 25 && strcmp(argv[1], "loop") == 0) return loop(argv + 2);
  fprintf(stderr, "usage: see the comment at the top of timing.c\n");
  return 1;
}
