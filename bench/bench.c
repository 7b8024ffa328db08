/*
 * bench: `make bench`.  Speed of the closed form against the time-domain
 * integration it replaces, measured side by side in one run on the paper's
 * half car (section 3.5) over a cosine pothole (a = 0.01 m, b = 1 m,
 * v = 10 m/s):
 *
 *   - point evaluations per second: every harmonic's coefficient at one
 *     (b, v) pair (coefficients_modal + coefficients_amplitudes), over a
 *     sweep of pairs so no two calls see the same input;
 *   - 1000-point curve families per second: coefficients_compute with both
 *     curve grids at 1000 points (Phi, C against b/v, alpha and C against
 *     v), the engine's work for a dashboard's plots, without JSON;
 *   - the oracle (tests/oracle: RK4 with Richardson extrapolation and a
 *     least-squares fit) for the same coefficients, at the cheapest step and
 *     window of a small ladder that still reproduces them to 1e-6;
 *   - the same half car with dampers (front c_s 1.5e5, c_t 1e4; rear c_s
 *     0.8e5, c_t 3e3 N s/m): its exact damped decomposition, the damped
 *     coefficients (damping_coefficients) per evaluation, and the oracle's
 *     fit of the decaying modes to 1e-6, cheapest of a ladder;
 *   - a 10 s, 1 kHz time history (simulate_run) of the damped and of the
 *     undamped half car, beside the oracle's forces at the same samples to
 *     1e-6 of the peak (oracle_forces, cheapest step of a ladder, the exact
 *     history as the reference).
 *
 * A bridge table (MATH.md section 8): a 200-point uncoupled DI-against-speed
 * curve (10 to 30 m/s) for the table's damped half car (c_s 2e4, c_t 1e3
 * N s/m on each axle) before its row-1 span (10 m, 14 Hz, 1e4 kg/m, 5
 * modes, start 2 m, 2000 Hz) behind a 2 cm, 0.6 m cosine pothole, by
 * bridge_run and by the bridge oracle (tests/oracle/bridge_oracle.c) at the
 * cheapest step of a ladder whose whole curve is within 1e-6 of the
 * closed form's (which the tests hold to 1e-8 of the oracle at its default
 * step), and the coupled integration's time per crossing and steps.
 *
 * A further table times the request path in process, without a network:
 * dtoa_format on 17-digit doubles, and routes_dispatch (decode, cache,
 * engine, encode) of the two requests bench/http-bench.sh sends as (a) and
 * (b), so that its server CPU per request can be split into this part and
 * what libmicrohttpd and the kernel add.
 *
 * Not a test: it prints a table and the targets of the issue, and exits 0
 * unless something fails to compute.  Timings are wall-clock on one thread.
 */
#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../tests/oracle/bridge_oracle.h"
#include "../tests/oracle/oracle.h"
#include "pipeline/pipeline.h"
#include "potholed/bridge.h"
#include "potholed/coefficients.h"
#include "potholed/damping.h"
#include "potholed/engine.h"
#include "potholed/modal.h"
#include "potholed/simulate.h"
#include "potholed/vehicle.h"
#include "server/config.h"
#include "server/message.h"
#include "server/service.h"
#include "json/dtoa.h"

static double now(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void machine(char *buf, size_t len)
{
    FILE *f = fopen("/proc/cpuinfo", "r");
    char line[512];

    snprintf(buf, len, "unknown CPU");
    if (f == NULL)
        return;
    while (fgets(line, sizeof(line), f))
        if (strncmp(line, "model name", 10) == 0) {
            char *c = strchr(line, ':');

            if (c != NULL) {
                snprintf(buf, len, "%s", c + 2);
                buf[strcspn(buf, "\n")] = '\0';
            }
            break;
        }
    fclose(f);
}

static void die(const char *what)
{
    fprintf(stderr, "bench: %s\n", what);
    exit(1);
}

/* K or C assembled (Kbar + Sv^T Kint Sv) for the oracle. */
static double *assembled(const struct ph_vehicle *v, bool damping)
{
    double *X = malloc(v->n * v->n * sizeof(double));

    if (X == NULL)
        die("memory");
    if (damping)
        vehicle_damping(v, X);
    else
        vehicle_supported_stiffness(v, X);
    return X;
}

struct history_bench {
    double simulate_s;   /* one simulate_run                         */
    double oracle_s;     /* oracle_forces, cheapest step to 1e-6      */
    double oracle_err;   /* its error, relative to the peak           */
    double oracle_steps; /* its steps per shortest scale            */
};

/*
 * A 10 s, 1 kHz history of v (decomposed in md) over road/oi at speed,
 * and the oracle at the cheapest of a ladder of steps that reproduces it
 * to 1e-6 of the peak force.
 */
static void bench_history(const struct ph_vehicle *v, const struct ph_modal *md,
                          const struct ph_road *road,
                          const struct oracle_irregularity *oi, double speed,
                          struct history_bench *out)
{
    static const double steps[] = {1000, 400, 200, 100, 50, 30, 20};
    struct ph_sim_query q = {speed, 10.0, 1000.0, false};
    struct ph_sim_result res;
    struct ph_problem pb;
    double *K = assembled(v, false),
           *C = vehicle_is_damped(v) ? assembled(v, true) : NULL;
    double t0, scale, wmax = md->omega[md->n - 1];
    double *of;
    size_t N, m = md->m;
    int reps = 0;

    error_problem_init(&pb);
    /* The fastest of the runs in 0.5 s: on a shared machine the mean
     * measures the neighbours as much as the code. */
    out->simulate_s = INFINITY;
    t0 = now();
    do {
        double t = now();

        if (reps > 0)
            simulate_free(&res);
        if (simulate_run(md, road, &q, &res, &pb) != PH_OK)
            die("simulate");
        out->simulate_s = fmin(out->simulate_s, now() - t);
        reps++;
    } while (now() - t0 < 0.5);
    N = res.samples;
    of = malloc(N * m * sizeof(double));
    if (of == NULL)
        die("memory");
    /* The shortest scale: the fastest period, or a damping time. */
    scale = 2 * M_PI / wmax;
    if (md->damped != NULL)
        for (size_t k = 0; k < md->damped->count; k++)
            scale =
                fmin(scale, 1.0 / fmax(-creal(md->damped->lambda[k]), 1e-300));
    out->oracle_s = -1;
    for (size_t s = 0; s < sizeof(steps) / sizeof(steps[0]); s++) {
        struct oracle_vehicle ov = {
            v->n, v->m, v->M, K, v->Sv, v->Kint, v->l, C, C ? v->Cint : NULL};
        double err = 0, peak = 0, t;

        t = now();
        if (oracle_forces(&ov, oi, 1, speed, res.time, N, scale / steps[s],
                          of) != 0)
            continue;
        t = now() - t;
        for (size_t i = 0; i < N; i++)
            for (size_t p = 0; p < m; p++) {
                err = fmax(err, fabs(of[i * m + p] - res.force[p * N + i]));
                peak = fmax(peak, fabs(res.force[p * N + i]));
            }
        if (err <= 1e-6 * peak && (out->oracle_s < 0 || t < out->oracle_s)) {
            out->oracle_s = t;
            out->oracle_err = err / peak;
            out->oracle_steps = steps[s];
        }
    }
    if (out->oracle_s < 0)
        die("no oracle step reached 1e-6 on the history");
    free(of);
    free(K);
    free(C);
    simulate_free(&res);
}

/* The text of path (bench/request-a.json and request-b.json, the bodies
 * bench/http-bench.sh sends as (a) and (b)), NUL-terminated. */
static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *s = malloc(1 << 16);
    size_t n;

    if (f == NULL || s == NULL)
        die("cannot read bench/request-a.json or request-b.json (run from the "
            "top of the repository, as make bench does)");
    n = fread(s, 1, (1 << 16) - 1, f);
    fclose(f);
    while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == '\r'))
        n--;
    s[n] = '\0';
    return s;
}

/* Seconds per routes_dispatch of body, the least of five batches of about
 * `batch` seconds each (the first call, a cache miss, not counted);
 * *bytes gets the answer's length. */
static double dispatch_time(struct ph_service *svc, const char *body,
                            double batch, size_t *bytes)
{
    struct ph_http_request rq = {.method = "POST",
                                 .path = "/coefficients",
                                 .content_type = "application/json",
                                 .body = body,
                                 .body_len = strlen(body)};
    double best = 1e30;

    for (int b = -1; b < 5; b++) {
        double t0 = now(), t;
        long n = 0;

        do {
            struct ph_http_reply r;

            memset(&r, 0, sizeof(r));
            routes_dispatch(svc, &rq, &r);
            if (r.status != 200)
                die("a benchmark request was not answered 200");
            *bytes = r.len;
            service_reply_free(&r);
            n++;
        } while (b >= 0 && (t = now() - t0) < batch);
        if (b >= 0 && t / (double)n < best)
            best = t / (double)n;
    }
    return best;
}

static void bench_requests(void)
{
    enum { N = 200000 };
    static double x[N];
    struct ph_config cfg;
    struct ph_service svc;
    uint64_t s = UINT64_C(88172645463325252);
    char buf[DTOA_BUFSIZE], *body_a, *body_b;
    double best = 1e30, ta, tb;
    size_t sum = 0, bytes_a = 0, bytes_b = 0;

    /* Uniform in [0, 1) times 10^-4 .. 10^7: 16 or 17 digits, as the
     * engine's results mostly are. */
    for (int i = 0; i < N; i++) {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        x[i] = (double)(s >> 11) * 0x1p-53 * pow(10.0, (double)(s % 12) - 4);
    }
    for (int r = 0; r < 7; r++) {
        double t0 = now(), t;

        for (int i = 0; i < N; i++)
            sum += dtoa_format(x[i], buf);
        t = (now() - t0) / N;
        if (t < best)
            best = t;
    }
    config_defaults(&cfg);
    if (service_init(&svc, &cfg, "", 0) != PH_OK)
        die("service_init");
    body_a = slurp("bench/request-a.json");
    body_b = slurp("bench/request-b.json");
    ta = dispatch_time(&svc, body_a, 0.2, &bytes_a);
    tb = dispatch_time(&svc, body_b, 0.4, &bytes_b);
    free(body_a);
    free(body_b);
    service_free(&svc);
    printf(
        "\nThe request path in process (no network; least of 5 batches):\n\n");
    printf("| measure | value |\n|---|---|\n");
    printf("| dtoa_format, a double of 16 or 17 digits | %.1f ns |\n",
           best * 1e9);
    printf("| routes_dispatch of (a), quarter car, one point, cache hit "
           "(%zu-byte answer) | %.2f us |\n",
           bytes_a, ta * 1e6);
    printf("| routes_dispatch of (b), half car, both curves at 1000 points, "
           "cache hit (%zu-byte answer) | %.3f ms |\n",
           bytes_b, tb * 1e3);
    printf("\n(checksum %zu)\n", sum);
}

/* ---- bridges --------------------------------------------------------- */

#define BRIDGE_SPEEDS 200

/* The 200-point DI curve by bridge_run into di; returns the seconds. */
static double bridge_curve(const struct ph_modal *md,
                           const struct ph_road *road,
                           const struct ph_bridge *b, double *di)
{
    double t = now();

    for (int i = 0; i < BRIDGE_SPEEDS; i++) {
        double v = 10.0 + 20.0 * i / (BRIDGE_SPEEDS - 1);
        struct ph_bridge_result r;
        struct ph_problem pb;

        error_problem_init(&pb);
        memset(&r, 0, sizeof(r));
        if (bridge_run(md, road, b, v, PH_BRIDGE_UNCOUPLED, false, 0, &r,
                       &pb) != PH_OK)
            die("bridge_run");
        di[i] = r.resp[0].dynamic_increment;
        bridge_free(&r);
    }
    return now() - t;
}

/* The same curve by the oracle at max_step h; returns the seconds, or -1. */
static double oracle_curve(const struct oracle_vehicle *ov,
                           const unsigned char *gravity,
                           const struct oracle_irregularity *oi,
                           const struct oracle_bridge *ob, double h, double *di)
{
    double t = now();

    for (int i = 0; i < BRIDGE_SPEEDS; i++) {
        double v = 10.0 + 20.0 * i / (BRIDGE_SPEEDS - 1);
        struct oracle_bridge_result r;

        if (oracle_bridge_run(ov, gravity, oi, 1, ob, v, ORACLE_UNCOUPLED, h,
                              &r) != 0)
            return -1;
        di[i] = r.dynamic_increment;
        oracle_bridge_free(&r);
    }
    return now() - t;
}

static void bench_bridge(void)
{
    const struct ph_axle ax[2] = {{1.5, 2000, 4e6, 1.2e7},
                                  {-1.5, 2000, 4e6, 1.2e7}};
    const struct ph_axle_damping dm[2] = {{2e4, 1e3}, {2e4, 1e3}};
    struct ph_vehicle_limits lim = {200, 64};
    /* Steps per period of the fifth bridge mode (350 Hz); the samples
     * (0.5 ms) already cut every step to 5.7 per period or fewer. */
    static const double ladder[] = {1, 6, 10, 20, 50};
    const double T5 = 1.0 / (25.0 * 14.0);
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road = {0};
    struct ph_bridge b = {0};
    struct oracle_bridge ob = {0};
    struct oracle_irregularity oi = {ORACLE_COSINE, 0.02, 0.6, 0.0, 0,
                                     NULL,          NULL};
    struct ph_problem pb;
    double de[BRIDGE_SPEEDS], dor[BRIDGE_SPEEDS], engine_s = INFINITY;
    double oracle_s = -1, oracle_err = 0, oracle_steps = 0, coupled_s;
    double oracle_coupled_s, *K, *C;
    size_t coupled_steps = 0, oracle_coupled_steps = 0;
    int reps = 0;

    error_problem_init(&pb);
    if (vehicle_rigid_body_damped(36000, 144000, ax, dm, 2, &lim, &v, &pb) !=
            PH_OK ||
        engine_validate_decompose(&v, &md, &pb) != PH_OK)
        die("bridge vehicle");
    road.count = 1;
    road.items = calloc(1, sizeof(*road.items));
    if (road.items == NULL)
        die("memory");
    road.items[0].shape = PH_SHAPE_COSINE;
    road.items[0].depth = 0.02;
    road.items[0].width = 0.6;
    if (irregularity_validate(&road, &pb) != PH_OK)
        die("bridge road");
    b.span = ob.span = 10;
    b.mass_per_length = ob.mass_per_length = 1e4;
    b.frequency_hz = ob.frequency_hz = 14;
    b.damping_ratio = ob.damping_ratio = 0.02;
    b.modes = ob.modes = 5;
    b.start = ob.start = 2.0;
    b.sample_rate = ob.sample_rate = 2000;
    b.band = PH_BRIDGE_DEFAULT_BAND;
    if (bridge_validate(&b, &pb) != PH_OK)
        die("bridge");

    /* The fastest of the curves in 1 s (a shared machine). */
    {
        double t0 = now();

        do {
            engine_s = fmin(engine_s, bridge_curve(&md, &road, &b, de));
            reps++;
        } while (now() - t0 < 1.0);
    }
    K = assembled(&v, false);
    C = assembled(&v, true);
    {
        struct oracle_vehicle ov = {v.n,    v.m, v.M, K,     v.Sv,
                                    v.Kint, v.l, C,   v.Cint};

        /* The cheapest rung (they are in ascending cost) whose whole curve
         * is within 1e-6 of the closed form's. */
        for (size_t s = 0; s < sizeof(ladder) / sizeof(ladder[0]); s++) {
            double err = 0, t = oracle_curve(&ov, v.gravity, &oi, &ob,
                                             T5 / ladder[s], dor);

            if (t < 0)
                die("bridge oracle");
            for (int i = 0; i < BRIDGE_SPEEDS; i++)
                err = fmax(err, fabs(dor[i] - de[i]));
            if (err <= 1e-6) {
                oracle_s = t;
                oracle_err = err;
                oracle_steps = ladder[s];
                break;
            }
        }
        if (oracle_s < 0)
            die("no oracle step reached 1e-6 on the DI curve");

        /* The coupled crossing at 20 m/s: engine and oracle (its default). */
        coupled_s = INFINITY;
        {
            double t0 = now();

            do {
                struct ph_bridge_result r;
                double t = now();

                memset(&r, 0, sizeof(r));
                if (bridge_run(&md, &road, &b, 20.0, PH_BRIDGE_COUPLED, false,
                               0, &r, &pb) != PH_OK)
                    die("bridge_run coupled");
                coupled_s = fmin(coupled_s, now() - t);
                coupled_steps = r.resp[1].steps;
                bridge_free(&r);
            } while (now() - t0 < 1.0);
        }
        {
            struct oracle_bridge_result r;
            double t = now();

            if (oracle_bridge_run(&ov, v.gravity, &oi, 1, &ob, 20.0,
                                  ORACLE_COUPLED, 0.0, &r) != 0)
                die("bridge oracle coupled");
            oracle_coupled_s = now() - t;
            oracle_coupled_steps = r.steps;
            oracle_bridge_free(&r);
        }
    }

    printf("\nbridges: the table's damped half car (c_s 2e4, c_t 1e3 N s/m), "
           "2 cm x 0.6 m cosine pothole, 10 m span at 14 Hz, 1e4 kg/m, 5 "
           "modes, start 2 m, 2000 Hz\n\n");
    printf("| measure | value |\n|---|---|\n");
    printf("| uncoupled DI curve, %d speeds 10-30 m/s, bridge_run (fastest "
           "of %d) | %.3f s (%.2f ms a speed) |\n",
           BRIDGE_SPEEDS, reps, engine_s, 1e3 * engine_s / BRIDGE_SPEEDS);
    printf("| the same curve by the bridge oracle to 1e-6 on DI (max_step "
           "%.3g ms, cut to one RK4 step per piece between samples and "
           "events (0.5 ms) or finer; largest DI difference from "
           "bridge_run %.1e) | %.3f s |\n",
           1e3 * T5 / oracle_steps, oracle_err, oracle_s);
    printf("| oracle / bridge_run | %.3g x |\n", oracle_s / engine_s);
    printf("| coupled crossing at 20 m/s, bridge_run (road and smooth road; "
           "fastest run) | %.2f ms, %zu steps |\n",
           1e3 * coupled_s, coupled_steps);
    printf("| the same by the oracle at its default step (1e-12) | %.3f s, "
           "%zu RK4 steps |\n",
           oracle_coupled_s, oracle_coupled_steps);
    free(K);
    free(C);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- parameter studies ----------------------------------------------- */

#define STUDY_VALUES 100

/* The quarter car, or the tractor-semitrailer of
 * examples/tractor-semitrailer.json (`articulated`: 8 DOFs, 5 contacts),
 * with the (first axle's) suspension stiffness at ks. */
static void study_vehicle(char *out, size_t len, bool five, const char *ks)
{
    if (!five) {
        snprintf(out, len,
                 "\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":"
                 "36000,\"unsprung_mass\":4000,\"suspension_stiffness\":%s,"
                 "\"tire_stiffness\":2.4e7}",
                 ks);
        return;
    }
    snprintf(out, len,
             "\"vehicle\":{\"model\":\"articulated\",\"tractor\":{\"mass\":"
             "4500,\"pitch_inertia\":4604},\"trailer\":{\"mass\":31450,"
             "\"pitch_inertia\":16302},\"kingpin\":{\"tractor_position\":"
             "-2.15,\"trailer_position\":6.15},\"axles\":["
             "{\"body\":\"tractor\",\"position\":0.5,\"unsprung_mass\":700,"
             "\"suspension_stiffness\":%s,\"tire_stiffness\":1.75e6},"
             "{\"body\":\"tractor\",\"position\":-2.5,\"unsprung_mass\":"
             "1100,\"suspension_stiffness\":1e6,\"tire_stiffness\":3.5e6},"
             "{\"body\":\"trailer\",\"position\":-1.8,\"unsprung_mass\":750,"
             "\"suspension_stiffness\":7.5e5,\"tire_stiffness\":3.5e6},"
             "{\"body\":\"trailer\",\"position\":-2.9,\"unsprung_mass\":750,"
             "\"suspension_stiffness\":7.5e5,\"tire_stiffness\":3.5e6},"
             "{\"body\":\"trailer\",\"position\":-4.0,\"unsprung_mass\":750,"
             "\"suspension_stiffness\":7.5e5,\"tire_stiffness\":3.5e6}]}",
             ks);
}

/* Seconds of one pipeline_run of body (job), no cache. */
static double run_once(enum ph_job job, const char *body,
                       const struct ph_limits *lim)
{
    struct ph_pipeline_in in = {
        .job = job, .body = body, .len = strlen(body), .limits = lim};
    struct ph_pipeline_out out;
    struct ph_problem pb;
    double t0 = now(), t;

    error_problem_init(&pb);
    if (pipeline_run(&in, &out, &pb) != PH_OK)
        die(pb.detail);
    t = now() - t0;
    free(out.body);
    return t;
}

/* A 100-value study against 100 /coefficients requests, in process and
 * without a cache (each value decomposed either way); least of 5. */
static void bench_study(void)
{
    struct ph_limits lim;
    static char docs[STUDY_VALUES][4096];
    char veh[2048], study[8192], vals[2048];
    size_t o = 0;

    engine_default_limits(&lim);
    lim.max_work = 1e12;
    printf("\nA parameter study of %d values against %d POST /coefficients "
           "requests, in process (pipeline_run, no cache: every value "
           "decomposed; least of 5):\n\n",
           STUDY_VALUES, STUDY_VALUES);
    printf(
        "| vehicle | one study | %d requests | ratio |\n|---|---:|---:|---:|\n",
        STUDY_VALUES);
    for (int five = 0; five < 2; five++) {
        double ts = 1e30, tc = 1e30;

        o = 0;
        for (int k = 0; k < STUDY_VALUES; k++) {
            char ks[32];

            snprintf(ks, sizeof(ks), "%.0f",
                     five ? 2e5 + 6e3 * k : 2e6 + 6e4 * k);
            o += (size_t)snprintf(vals + o, sizeof(vals) - o, "%s%s",
                                  k ? "," : "", ks);
            study_vehicle(veh, sizeof(veh), five, ks);
            snprintf(docs[k], sizeof(docs[k]),
                     "{%s,\"irregularity\":{\"shape\":\"cosine\",\"depth\":"
                     "0.01,\"width\":1.2},\"speed\":20}",
                     veh);
        }
        study_vehicle(veh, sizeof(veh), five, "8e6");
        snprintf(study, sizeof(study),
                 "{%s,\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,"
                 "\"width\":1.2},\"speed\":20,\"study\":{\"pointers\":[\"%s\"],"
                 "\"values\":[%s]}}",
                 veh,
                 five ? "/vehicle/axles/0/suspension_stiffness"
                      : "/vehicle/suspension_stiffness",
                 vals);
        for (int r = 0; r < 5; r++) {
            double t = run_once(PH_JOB_STUDY, study, &lim), c = 0.0;

            ts = t < ts ? t : ts;
            for (int k = 0; k < STUDY_VALUES; k++)
                c += run_once(PH_JOB_COEFFICIENTS, docs[k], &lim);
            tc = c < tc ? c : tc;
        }
        printf("| %s | %.3f ms | %.3f ms | %.2f |\n",
               five ? "tractor-semitrailer (articulated, 8 DOFs, 5 contacts)"
                    : "quarter car",
               ts * 1e3, tc * 1e3, tc / ts);
    }
}

int main(void)
{
    const struct ph_axle ax[2] = {{1.5, 2000, 4e6, 1.2e7},
                                  {-1.5, 2000, 4e6, 1.2e7}};
    struct ph_vehicle_limits vl = {200, 64};
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;
    struct ph_irregularity irr = {0};
    struct ph_road road = {0};
    struct ph_grouping g;
    struct ph_query q = {0};
    double complex c[8], co[8];
    double C[8], t0, dt, sink = 0.0, t_free;
    double point_rate, family_rate, oracle_time = -1, best_err = -1;
    double best_window = 0, best_steps = 0;
    long evals = 0, families = 0;
    char cpu[256];

    error_problem_init(&pb);
    if (vehicle_rigid_body(36000, 144000, ax, 2, &vl, &v, &pb) != PH_OK ||
        modal_decompose(&v, &md, &pb) != PH_OK)
        die("the half car does not decompose");
    irr.shape = PH_SHAPE_COSINE;
    irr.depth = 0.01;
    irr.width = 1.0;
    road.count = 1;
    road.items = &irr;
    if (irregularity_validate(&road, &pb) != PH_OK ||
        coefficients_group(&md, 0.01, &g) != PH_OK)
        die("setup");

    /* Point evaluations: ~1 s of a (b, v) sweep. */
    t0 = now();
    do {
        for (int i = 0; i < 10000; i++) {
            double b = 0.1 + 0.001 * (i % 1000);
            double speed = 5.0 + 0.003 * (double)(i % 10000);

            coefficients_modal(&md, &road, speed, b, c, NULL);
            coefficients_amplitudes(&g, md.m, c, C);
            sink += C[0];
        }
        evals += 10000;
        dt = now() - t0;
    } while (dt < 1.0);
    point_rate = (double)evals / dt;

    /* Curve families at 1000 points. */
    q.speed = 10;
    q.tolerance = 0.01;
    q.want_b_over_v = q.want_speed = true;
    q.b_over_v = (struct ph_grid){0.005, 1.0, 1000};
    q.speeds = (struct ph_grid){2.0, 40.0, 1000};
    t0 = now();
    do {
        struct ph_result r;

        if (coefficients_compute(&md, &road, &q, &r, &pb) != PH_OK)
            die("curves");
        sink += r.curves.coef_bv[17];
        coefficients_free(&r);
        families++;
        dt = now() - t0;
    } while (dt < 1.0);
    family_rate = (double)families / dt;

    /* The oracle: the cheapest (window, step) of a ladder that still gives
     * every c_jp to 1e-6 of the largest. */
    coefficients_modal(&md, &road, 10.0, 0.0, c, &t_free);
    {
        double *K = malloc(16 * sizeof(double));
        static const double windows[] = {50, 35, 25, 15, 10};
        static const double steps[] = {1000, 400, 200, 100, 50, 30};
        double cmax = 0;

        if (K == NULL)
            die("memory");
        vehicle_supported_stiffness(&v, K);
        for (int i = 0; i < 8; i++)
            cmax = fmax(cmax, cabs(c[i]));
        for (size_t w = 0; w < 5; w++)
            for (size_t s = 0; s < 6; s++) {
                struct oracle_vehicle ov = {4,      2,   v.M,  K,   v.Sv,
                                            v.Kint, v.l, NULL, NULL};
                struct oracle_irregularity oi = {
                    ORACLE_COSINE, 0.01, 1.0, 0.0, 0, NULL, NULL};
                struct oracle_options opt = {windows[w], 0.0};
                double err = 0, t;

                /* The step rule of oracle.h with `steps` per shortest
                 * period (passage 0.1 s is longer than 2 pi / w_max). */
                opt.max_step = 2 * M_PI / md.omega[md.n - 1] / steps[s];
                t = now();
                if (oracle_fit(&ov, &oi, 1, 10.0, md.omega, md.n, t_free, &opt,
                               co, NULL) != 0)
                    continue;
                t = now() - t;
                for (int i = 0; i < 8; i++)
                    err = fmax(err, cabs(co[i] - c[i]) / cmax);
                if (err <= 1e-6 && (oracle_time < 0 || t < oracle_time)) {
                    oracle_time = t;
                    best_err = err;
                    best_window = windows[w];
                    best_steps = steps[s];
                }
            }
        free(K);
    }
    if (oracle_time < 0)
        die("no oracle setting reached 1e-6");

    /* ---- the damped half car ---------------------------------------- */
    {
        const struct ph_axle_damping dm[2] = {{1.5e5, 1e4}, {0.8e5, 3e3}};
        struct ph_vehicle vd;
        struct ph_modal mdd;
        struct oracle_irregularity oi = {ORACLE_COSINE, 0.01, 1.0, 0.0, 0,
                                         NULL,          NULL};
        double complex d[8], dco[8];
        double dmax = 0, dec_time, drate, dorc = -1, dorc_err = -1;
        double dorc_window = 0, dorc_steps = 0;
        long devals = 0;
        int reps = 0;
        struct history_bench hd, hu;

        if (vehicle_rigid_body_damped(36000, 144000, ax, dm, 2, &vl, &vd,
                                      &pb) != PH_OK)
            die("the damped half car");
        dec_time = INFINITY;
        t0 = now();
        do {
            double t = now();

            if (reps > 0)
                modal_free(&mdd);
            if (engine_validate_decompose(&vd, &mdd, &pb) != PH_OK)
                die("the damped half car does not decompose");
            dec_time = fmin(dec_time, now() - t);
            reps++;
        } while (now() - t0 < 0.5);
        if (mdd.damped->count != 4)
            die("the damped half car has not 4 decaying modes");

        t0 = now();
        do {
            for (int i = 0; i < 10000; i++) {
                double b = 0.1 + 0.001 * (i % 1000);
                double speed = 5.0 + 0.003 * (double)(i % 10000);

                damping_coefficients(&mdd, &road, speed, b, d, NULL);
                for (int k = 0; k < 8; k++)
                    C[k] = cabs(d[k]);
                sink += C[0];
            }
            devals += 10000;
            dt = now() - t0;
        } while (dt < 1.0);
        drate = (double)devals / dt;

        damping_coefficients(&mdd, &road, 10.0, 0.0, d, &t_free);
        for (int i = 0; i < 8; i++)
            dmax = fmax(dmax, cabs(d[i]));
        {
            static const double windows[] = {10, 6, 4, 3, 2};
            static const double steps[] = {1000, 400, 200, 100, 50, 30};
            double *K = assembled(&vd, false), *Cd = assembled(&vd, true);

            for (size_t w = 0; w < 5; w++)
                for (size_t s = 0; s < 6; s++) {
                    struct oracle_vehicle ov = {
                        4, 2, vd.M, K, vd.Sv, vd.Kint, vd.l, Cd, vd.Cint};
                    struct oracle_options opt = {windows[w], 0.0};
                    double err = 0, t;

                    opt.max_step = 2 * M_PI / mdd.omega[mdd.n - 1] / steps[s];
                    t = now();
                    if (oracle_fit_decaying(&ov, &oi, 1, 10.0,
                                            mdd.damped->lambda, 4, t_free, &opt,
                                            dco, NULL) != 0)
                        continue;
                    t = now() - t;
                    for (int i = 0; i < 8; i++)
                        err = fmax(err, cabs(dco[i] - d[i]) / dmax);
                    if (err <= 1e-6 && (dorc < 0 || t < dorc)) {
                        dorc = t;
                        dorc_err = err;
                        dorc_window = windows[w];
                        dorc_steps = steps[s];
                    }
                }
            free(K);
            free(Cd);
        }
        if (dorc < 0)
            die("no oracle setting reached 1e-6 on the damped half car");
        bench_history(&vd, &mdd, &road, &oi, 10.0, &hd);
        bench_history(&v, &md, &road, &oi, 10.0, &hu);

        printf("damped half car (front c_s 1.5e5, c_t 1e4; rear 0.8e5, 3e3 N "
               "s/m), the same pothole and speed\n\n");
        printf("| measure | value |\n|---|---|\n");
        printf("| exact damped decomposition (validation, modes, dgeev of 8 "
               "x 8, V^-1; fastest run) | %.1f us |\n",
               1e6 * dec_time);
        printf("| damped (b, v) point evaluations per second | %.3g |\n",
               drate);
        printf("| oracle, the same decaying coefficients to 1e-6 (window %.0f "
               "s, %.0f steps per period, error %.1e) | %.3f s |\n",
               dorc_window, dorc_steps, dorc_err, dorc);
        printf("| speed-up of one damped point evaluation over the oracle | "
               "%.3g x |\n",
               dorc * drate);
        printf("| 10 s, 1 kHz history (10001 samples), damped: simulate "
               "(fastest run) | %.2f ms |\n",
               1e3 * hd.simulate_s);
        printf("| the same from the oracle to 1e-6 of the peak (%.0f steps per "
               "shortest scale, error %.1e) | %.3f s |\n",
               hd.oracle_steps, hd.oracle_err, hd.oracle_s);
        printf("| 10 s, 1 kHz history, undamped: simulate (fastest run) | "
               "%.2f ms |\n",
               1e3 * hu.simulate_s);
        printf("| the same from the oracle to 1e-6 of the peak (%.0f steps per "
               "shortest period, error %.1e) | %.3f s |\n\n",
               hu.oracle_steps, hu.oracle_err, hu.oracle_s);
        modal_free(&mdd);
        vehicle_free(&vd);
    }

    machine(cpu, sizeof(cpu));
    printf("potholed bench: the paper's half car, cosine pothole a = 0.01 m, "
           "b = 1 m, v = 10 m/s\n");
    printf("machine: %s, one thread\n\n", cpu);
    printf("| measure | value | target |\n|---|---|---|\n");
    printf("| (b, v) point evaluations per second | %.3g | >= 1e6 |\n",
           point_rate);
    printf("| time per point evaluation | %.0f ns | |\n", 1e9 / point_rate);
    printf("| 1000-point curve families per second | %.1f | |\n", family_rate);
    printf("| oracle, same coefficients to 1e-6 (window %.0f s, %.0f steps "
           "per period, error %.1e) | %.3f s | |\n",
           best_window, best_steps, best_err, oracle_time);
    printf("| speed-up of one point evaluation over the oracle | %.3g x | "
           ">= 1e4 |\n",
           oracle_time * point_rate);
    printf("\n(checksum %.6g)\n", sink);
    bench_bridge();
    bench_requests();
    bench_study();
    coefficients_grouping_free(&g);
    modal_free(&md);
    vehicle_free(&v);
    return 0;
}
