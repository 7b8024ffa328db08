/*
 * fixtures: the vehicles and helpers the Criterion suites share.
 *
 * Each fx_* builder fills a struct ph_vehicle the caller owns (vehicle_free)
 * and fails the running test (cr_assert) if anything goes wrong.
 */
#ifndef POTHOLED_TEST_FIXTURES_H
#define POTHOLED_TEST_FIXTURES_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>

#include "potholed/engine.h"
#include "json/codec.h"

/* The paper's quarter car (section 3.3) with suspension stiffness ks:
 * 8e6 steel, 4e6 air (section 4). */
void fx_quarter_car(struct ph_vehicle *v, double ks);
/* The paper's half car (section 3.5, Figs. 6-11): statically determinate. */
void fx_half_car(struct ph_vehicle *v);
/* A rigid body on three axles (a tridem truck on one frame): statically
 * indeterminate, axle frequencies well apart. */
void fx_tridem(struct ph_vehicle *v);
/* An 8-DOF, 4-contact tractor and semi-trailer coupled by a fifth-wheel
 * spring, given as matrices: statically indeterminate. */
void fx_matrices8(struct ph_vehicle *v);

/* The four test vehicles by kind, for table-driven suites. */
enum fx_kind { FX_QUARTER, FX_HALF, FX_TRIDEM, FX_MATRICES8, FX_NKINDS };
void fx_vehicle(enum fx_kind kind, struct ph_vehicle *v);

/* A cosine or half-sine irregularity (owning nothing). */
struct ph_irregularity fx_shaped(enum ph_shape shape, double depth,
                                 double width, double offset);
/* A validated road of one such irregularity at offset 0 (the caller owns
 * it: irregularity_road_free). */
void fx_road(struct ph_road *road, enum ph_shape shape, double depth,
             double width);

/* Damped vehicles: the quarter car with c_s = 3e5, c_t = 2e4 N s/m; the
 * half car with different front and rear dampers; fx_matrices8 with
 * dampers beside its springs in no proportion to them. */
void fx_damped_quarter_car(struct ph_vehicle *v);
void fx_damped_half_car(struct ph_vehicle *v);
void fx_damped_matrices8(struct ph_vehicle *v);
/* By kind (FX_TRIDEM gives the matrices vehicle too). */
void fx_damped_vehicle(enum fx_kind kind, struct ph_vehicle *v);

/* engine_validate_decompose that must succeed (the damped part too). */
void fx_decompose(const struct ph_vehicle *v, struct ph_modal *md);

/* Kbar + Sv^T Kint Sv (damping false) or Cbar + Sv^T Cint Sv (true),
 * written out here, independently of the engine; the caller frees. */
double *fx_supported(const struct ph_vehicle *v, bool damping);

/* modal_decompose that must succeed. */
void fx_modal(const struct ph_vehicle *v, struct ph_modal *md);

/* The contents of a file under the source tree (path relative to it), NUL
 * terminated; the caller frees. */
char *fx_read(const char *relpath, size_t *len);

/* tests/data/paper.json, parsed (new reference). */
json_t *fx_paper(void);

/* Runs a shell command in the source tree (the e2e suites' way to call
 * the binary): its standard output (new, NUL-terminated) and its exit
 * status into *status (-1 when it did not exit). */
char *fx_run(const char *cmd, int *status);

/* s parsed as JSON (duplicate keys refused), or the test fails. */
json_t *fx_parse(const char *s);

/* Relative difference |a - b| / max(|b|, tiny). */
double fx_rel(double a, double b);

#endif
