/* The floor of the FMI 3.0 C call path: a co-simulation "FMU" that does the least a binary can do
   per call (one struct, one first-order state, no argument checks, no modes). scripts/bench.py
   times it next to the project's FMUs in the same run and divides by it: absolute times differ
   from machine to machine, the ratios much less. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct {
  double in[32];
  double x;
  double t;
} Minimal;

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                  bool logging, bool event_mode, bool early_return, const uint32_t *required,
                                  size_t n_required, void *env, void *log, void *intermediate) {
  return calloc(1, sizeof(Minimal));
}
void fmi3FreeInstance(void *i) { free(i); }
int fmi3EnterInitializationMode(void *i, bool tol_defined, double tol, double t0, bool stop_defined, double stop) {
  return 0;
}
int fmi3ExitInitializationMode(void *i) { return 0; }
int fmi3SetFloat64(void *i, const uint32_t *vr, size_t n, const double *v, size_t nv) {
  Minimal *m = i;
  for (size_t k = 0; k < n; k++) m->in[vr[k] & 31] = v[k];
  return 0;
}
int fmi3GetFloat64(void *i, const uint32_t *vr, size_t n, double *v, size_t nv) {
  Minimal *m = i;
  for (size_t k = 0; k < n; k++) v[k] = (vr[k] & 31) ? m->in[vr[k] & 31] : m->x;
  return 0;
}
int fmi3SetInt64(void *i, const uint32_t *vr, size_t n, const int64_t *v, size_t nv) { return 0; }
int fmi3SetBoolean(void *i, const uint32_t *vr, size_t n, const bool *v, size_t nv) { return 0; }
int fmi3DoStep(void *i, double t, double h, bool no_set_prior, bool *event, bool *terminate, bool *early,
               double *last) {
  Minimal *m = i;
  m->x += h * (m->in[1] - m->x);
  m->t = t + h;
  *event = *terminate = *early = false;
  *last = t + h;
  return 0;
}
