/*
 * harness: what the integration suites (tests/integration/test_*.c) share.
 *
 * - The daemon: hx_start runs the real binary (POTHOLED_BIN serve --port 0
 *   --bind 127.0.0.1 and the test's flags) with its stderr in a temporary
 *   file, and reads the port from its "listening on" line.  Every daemon is
 *   registered; hx_cleanup, each test's .fini, stops (SIGTERM, then
 *   SIGKILL after 2 s) and reaps whatever is still running, and the
 *   daemon also dies with the test
 *   process (PR_SET_PDEATHSIG), so a failed assertion never leaves one
 *   behind.
 * - HTTP through libcurl: hx_http never asserts, so worker threads may call
 *   it; every response it receives is appended to the contract log
 *   (POTHOLED_CONTRACT_LOG) as one JSON line.
 * - Raw TCP: hx_connect, hx_send, hx_raw_read and hx_parse_response, for
 *   what curl cannot send (smuggling framings, half a body).
 * - /metrics: hx_metric reads one sample; hx_promtool runs `promtool check
 *   metrics` on a text.
 * - Documents: request and vehicle documents built with jansson, and
 *   hx_expect, the same request computed in-process by the engine.
 *
 * Every function whose name does not say otherwise fails the running test
 * (cr_assert) on error and must be called from the test's own thread.
 */
#ifndef POTHOLED_TEST_HARNESS_H
#define POTHOLED_TEST_HARNESS_H

#include <curl/curl.h>
#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>

#ifndef POTHOLED_BIN
#error "POTHOLED_BIN must name the potholed binary under test"
#endif
#ifndef POTHOLED_SRCDIR
#error "POTHOLED_SRCDIR must name the source tree"
#endif

/*
 * POTHOLED_TEST_SLOW: a factor (1 to 100, default 1) for every time limit
 * of the test binary, for runs that are slow on purpose, such as `make
 * test-valgrind`.  It multiplies each test's Criterion .timeout (a hook in
 * harness.c, before any test starts) and the limits below; the suites
 * multiply their own waits by hx_slow().  A plain run keeps the margins it
 * always had.
 */
double hx_slow(void);

/* Seconds a daemon gets to print its port, a request to be answered. */
#define HX_START_TIMEOUT_S (15.0 * hx_slow())
#define HX_HTTP_TIMEOUT_S  (15.0 * hx_slow())

/* ---- the daemon --------------------------------------------------------- */

struct hx_daemon {
    pid_t pid;
    unsigned port;
    char log_path[64]; /* its stderr (and stdout)            */
    bool reaped;
    int exit_status; /* when reaped: the exit code, else -1 */
    int term_signal; /* when reaped: the signal, else 0     */
};

/*
 * Starts the daemon with flags (a NULL-terminated list, or NULL) after
 * "serve --port 0 --bind 127.0.0.1", and waits for its port.  The
 * environment is the test's without POTHOLED_* variables.
 */
void hx_start(struct hx_daemon *d, const char *const *flags);

/* Sends sig to the daemon (it must still be running). */
void hx_signal(const struct hx_daemon *d, int sig);

/*
 * Waits up to timeout_s for the daemon to exit and reaps it.  Returns true
 * when it exited in time (d->exit_status, d->term_signal are then set).
 * Never asserts.
 */
bool hx_wait_exit(struct hx_daemon *d, double timeout_s);

/*
 * SIGTERM, then waits up to timeout_s; asserts that the daemon exited with
 * status 0 in time (else it is killed and the test fails).
 */
void hx_stop(struct hx_daemon *d, double timeout_s);

/* .fini of every test: stops and reaps the daemons still running, and
 * removes the token file of hx_token_file. */
void hx_cleanup(void);

/* A token file of mode 0600 (as SECURITY.md asks) holding token and a
 * newline, for --auth-token-file: its path (the harness's, until
 * hx_cleanup removes the file). */
const char *hx_token_file(const char *token);

/* What the daemon has written on stderr so far (new, NUL-terminated). */
char *hx_log(const struct hx_daemon *d);

/* Waits up to timeout_s for needle to appear in the daemon's stderr. */
bool hx_log_wait(const struct hx_daemon *d, const char *needle,
                 double timeout_s);

/*
 * Waits up to timeout_s for an access-log line (a JSON line with a
 * "method" member) of method, path and status, and returns it (new
 * reference), or NULL.  skip earlier matches are passed over.
 */
json_t *hx_access_log(const struct hx_daemon *d, const char *method,
                      const char *path, int status, size_t skip,
                      double timeout_s);

/* ---- HTTP through libcurl ----------------------------------------------- */

struct hx_req {
    const char *method; /* GET, HEAD, POST, OPTIONS, ...            */
    const char *path;   /* with a query if any                      */
    /* Extra headers ("Name: value"; "Name:" removes curl's own),
     * NULL-terminated, or NULL.  "Expect:" is added unless one is
     * given. */
    const char *const *headers;
    const char *body; /* NULL: no body                             */
    size_t len;
    bool chunked; /* send the body chunked, chunk bytes a piece */
    size_t chunk;
};

struct hx_resp {
    long status; /* 0 when no response came               */
    char *body;  /* NUL-terminated, never NULL after a call */
    size_t len;
    char *content_type; /* NULL when absent                      */
    json_t *headers;    /* lower-case name -> value              */
    json_t *json;       /* the body parsed, when it is JSON      */
    long connects;      /* connections curl opened for it        */
    char error[CURL_ERROR_SIZE + 64]; /* "" or why it failed     */
};

/*
 * Sends rq to 127.0.0.1:port with curl (a fresh handle when NULL, else
 * that one, keeping its connection) and fills out.  Returns true when a
 * response came.  Never asserts: safe in worker threads.
 */
bool hx_http(CURL *curl, unsigned port, const struct hx_req *rq,
             struct hx_resp *out);

/* hx_http from the local address src (such as "127.0.0.30"), so that the
 * daemon sees another client.  Never asserts. */
bool hx_http_from(CURL *curl, unsigned port, const char *src,
                  const struct hx_req *rq, struct hx_resp *out);

/* hx_http_from (src may be NULL) that leaves the contract log alone: for
 * answers of megabytes, which would swell it without telling the contract
 * more than a small one.  Never asserts. */
bool hx_http_unlogged(CURL *curl, unsigned port, const char *src,
                      const struct hx_req *rq, struct hx_resp *out);

/* hx_http that must get a response. */
void hx_do(const struct hx_daemon *d, const struct hx_req *rq,
           struct hx_resp *out);
void hx_get(const struct hx_daemon *d, const char *path, struct hx_resp *out);
/* POST with Content-Type: application/json. */
void hx_post_json(const struct hx_daemon *d, const char *path, const char *body,
                  struct hx_resp *out);

void hx_resp_free(struct hx_resp *r);

/* A header of the response (name in any case), or NULL. */
const char *hx_header(const struct hx_resp *r, const char *name);

/*
 * Asserts that r is an RFC 9457 problem of status and type (a slug, such
 * as "unknown-vehicle"): Content-Type application/problem+json, and the
 * document's type, title, status, detail and errors.
 */
void hx_assert_problem(const struct hx_resp *r, long status, const char *slug);

/* The member of r's JSON body (asserting that it exists). */
json_t *hx_member(const struct hx_resp *r, const char *key);

/* Appends one response to the contract log, if POTHOLED_CONTRACT_LOG is set.
 * Never asserts. */
void hx_contract_log(const char *method, const char *path,
                     const struct hx_resp *r);

/* ---- raw TCP ------------------------------------------------------------ */

/* A connected socket to 127.0.0.1:port, or -1 with errno set. */
int hx_connect(unsigned port);

/* hx_connect from the local address src, another loopback address such
 * as "127.0.0.2", so that the daemon sees a second client. */
int hx_connect_from(unsigned port, const char *src);

/* Writes all of s (asserting). */
void hx_send(int fd, const char *s, size_t len);
void hx_send_str(int fd, const char *s);

/*
 * Writes as much of s as the peer takes: a reset or a closed connection
 * stops it instead of failing the test (a daemon may answer and close
 * before a hostile body is all sent).  Returns the bytes written.
 */
size_t hx_send_lenient(int fd, const void *s, size_t len);

/* Whether the peer has closed fd (end of file or a reset), without
 * waiting; bytes it sent are read and dropped. */
bool hx_peer_closed(int fd);

/*
 * Reads from fd until the peer closes the connection, `responses` complete
 * responses are in (0: no such stop), or timeout_s pass.  Returns the
 * bytes (new, NUL-terminated) and their count; *closed tells whether the
 * peer closed (EOF or a reset).
 */
char *hx_raw_read(int fd, double timeout_s, size_t responses, size_t *len,
                  bool *closed);

/*
 * Parses the first HTTP/1.1 response of buf (status line, headers, a body
 * of Content-Length bytes, a chunked body decoded, or the rest of buf when
 * it has neither and at_eof)
 * into out (which the caller frees).  Returns the bytes it used, or 0 when
 * buf holds no complete response.  Never asserts.
 */
size_t hx_parse_response(const char *buf, size_t len, bool at_eof,
                         struct hx_resp *out);

/* How many HTTP responses (status lines at a line start) buf holds. */
size_t hx_count_responses(const char *buf, size_t len);

/* How a raw read ended. */
enum hx_end {
    HX_END_TIMEOUT, /* still open when the time was up */
    HX_END_DONE,    /* the responses asked for came; still open */
    HX_END_EOF,     /* the peer closed: an end of file */
    HX_END_RESET    /* the peer reset the connection (or another error) */
};
const char *hx_end_name(enum hx_end end);

/*
 * hx_raw_read that tells an end of file from a reset: reads until the
 * peer closes, `responses` complete responses (Content-Length framed) are
 * in (0: no such stop), or timeout_s pass, and says which in *end.
 * Never asserts.
 */
char *hx_raw_read_end(int fd, double timeout_s, size_t responses, size_t *len,
                      enum hx_end *end);

/*
 * A non-blocking socket connecting from src (NULL: the kernel's choice) to
 * 127.0.0.1:port, the connection under way or made, or -1 with errno set;
 * once it polls writable, hx_connect_result says 0 or the connect's errno.
 * For bursts of thousands, which blocking connects would serialize behind a
 * full listen queue.  Never asserts.
 */
int hx_connect_async(unsigned port, const char *src);
int hx_connect_result(int fd);

/* hx_connect_from (src may be NULL) with a receive buffer of rcvbuf bytes,
 * set before the connect so that the window it offers stays small: a
 * client that reads slowly then holds little in its kernel.  Never
 * asserts. */
int hx_connect_rcvbuf(unsigned port, const char *src, int rcvbuf);

/* hx_connect_rcvbuf (rcvbuf 0: the default) that gives up after timeout_s
 * (errno ETIMEDOUT): a wedged daemon, whose listen queue is full, cannot
 * hold a worker thread for the minutes of the kernel's SYN retries.
 * Never asserts. */
int hx_connect_within(unsigned port, const char *src, int rcvbuf,
                      double timeout_s);

/*
 * One response read from a raw socket as it arrives, however framed
 * (Content-Length, chunked, or the end of the stream), at the pace the
 * caller chooses: a reader that takes 256 kB every 5 s.  Never asserts.
 */
struct hx_stream {
    int fd;
    char *buf; /* every byte received, NUL-terminated */
    size_t len, cap;
    size_t head;  /* bytes of the status line and fields; 0 until in */
    int status;   /* of the status line, once the head is in */
    bool chunked; /* Transfer-Encoding: chunked */
    long long clen;
    size_t walk;     /* where the next chunk-size line starts */
    bool complete;   /* the whole response is in */
    bool bad;        /* unparseable, or out of memory */
    enum hx_end end; /* HX_END_TIMEOUT while nothing ended it */
};
void hx_stream_init(struct hx_stream *s, int fd);
/* Reads up to max more bytes, until the response is complete, the peer
 * closes, or timeout_s pass; returns the bytes read this call. */
size_t hx_stream_read(struct hx_stream *s, size_t max, double timeout_s);
/* The complete response, its body put together from the chunks (out is
 * always filled; the caller frees it); false when it is not complete. */
bool hx_stream_response(const struct hx_stream *s, struct hx_resp *out);
/* Frees the bytes (not the socket). */
void hx_stream_free(struct hx_stream *s);

/* ---- /metrics ----------------------------------------------------------- */

/* The value of the sample "name{labels}" (exactly as written), or NAN. */
double hx_metric(const char *text, const char *sample);

/* GET /metrics and one sample of it (asserting that it is there). */
double hx_scrape(const struct hx_daemon *d, const char *sample);

/* The sum of the samples name{...} whose labels hold label (such as
 * status="500"; NULL: every one), or NAN when there is none. */
double hx_metric_sum(const char *text, const char *name, const char *label);

/* Runs `promtool check metrics` on text; returns its exit status and its
 * output (new) in *output. */
int hx_promtool(const char *text, size_t len, char **output);

/* ---- documents ---------------------------------------------------------- */

/* Vehicles (new references). */
json_t *hx_quarter_car(double ms, double mu, double ks, double kt);
/* The same quarter car written as matrices (gravity on both DOFs). */
json_t *hx_matrices_quarter_car(double ms, double mu, double ks, double kt);
/* The paper's half car of examples/half-car.json. */
json_t *hx_half_car(void);
/* A valid rigid body on 2 to 4 axles drawn from seed. */
json_t *hx_random_rigid_body(unsigned seed);

/* {"vehicle": vehicle (stolen), "irregularity": cosine, "speed"}. */
json_t *hx_request(json_t *vehicle, double depth, double width, double speed);
/* {"vehicle": vehicle (stolen)}. */
json_t *hx_vehicle_doc(json_t *vehicle);

/* Compact JSON with 17 digits (new string; json is not changed). */
char *hx_dump(const json_t *json);
/* hx_dump, then json_decref. */
char *hx_dump_free(json_t *json);
/* Parses text (asserting; new reference). */
json_t *hx_parse(const char *text);

/* A file of the source tree (relative path; new, NUL-terminated). */
char *hx_read_file(const char *relpath, size_t *len);

/* ---- the engine's own answer -------------------------------------------- */

struct hx_expect {
    char vehicle_id[65];
    size_t nharm, m;
    double *frequency_hz; /* nharm                 */
    double *coefficients; /* nharm x m: [h * m + p] */
    double *peak_bound;   /* m                     */
};

/* Decodes doc as the daemon does and computes it with the engine. */
void hx_expect_compute(const char *doc, struct hx_expect *ex);
void hx_expect_free(struct hx_expect *ex);

/*
 * Compares a /coefficients response document with ex: vehicle_id, every
 * harmonic's frequency and coefficients, and peak_bound, to rel relative.
 * Returns true when they agree, else false with the first difference in
 * why.  Never asserts: safe in worker threads.
 */
bool hx_expect_check(const struct hx_expect *ex, const json_t *response,
                     double rel, char *why, size_t whylen);

/* ---- overload ----------------------------------------------------------- */

/*
 * Whether r is the daemon's answer to overload: 503, Content-Type
 * application/problem+json, Retry-After: 1, a problem whose type ends in
 * "/overloaded", titled "Service is overloaded", of status 503, whose
 * detail names flag (NULL: any detail).  Else false, with why.  Never
 * asserts: safe in worker threads.
 */
bool hx_is_overloaded(const struct hx_resp *r, const char *flag, char *why,
                      size_t whylen);

/* Raises this process's RLIMIT_NOFILE soft limit to its hard limit (a
 * daemon started afterwards inherits it); returns the limit. */
long hx_raise_nofile(void);

/* From /proc (never assert): VmRSS in KiB, the open descriptors, and the
 * CPU seconds (user and system) of process pid; -1 or NAN when gone. */
long hx_rss_kib(pid_t pid);
long hx_fd_count(pid_t pid);
double hx_cpu_seconds(pid_t pid);

/* A TCP port of 127.0.0.1 free a moment ago (bound to port 0, then
 * closed), for a second listener such as --admin-port. */
unsigned hx_free_port(void);

/* A thread that samples pid's VmRSS every period_ms and keeps the
 * largest (KiB); stop returns it, and the samples taken in *samples. */
struct hx_rss_watch;
struct hx_rss_watch *hx_rss_watch_start(pid_t pid, long period_ms);
long hx_rss_watch_max(struct hx_rss_watch *w);
long hx_rss_watch_stop(struct hx_rss_watch *w, long *samples);

/*
 * Costly requests (new strings).  The CSV one is the paper's quarter car
 * over the 1 cm, 1.2 m cosine at 20 m/s with both curves at 100 000 points:
 * with Accept: text/csv its answer is about 23 MB, within every default
 * limit.  The CPU one is test_hostile.c's worst case: a 200-DOF chain on
 * 64 contacts crossing a zig-zag profile of `samples` points at 1e-3 m/s,
 * whose every phase is past 1e8 rad (the slow sine); its cost estimate is
 * 200 x (65 + 2 samples), under --max-work 5e6 up to 12467 samples.
 */
char *hx_costly_csv_request(void);
char *hx_costly_cpu_request(size_t dofs, size_t samples);

/* Monotonic seconds. */
double hx_now(void);
/* Sleeps ms milliseconds. */
void hx_sleep_ms(long ms);

/* A NULL-terminated list of strings: daemon flags, or request headers. */
#define HX_FLAGS(...) ((const char *const[]){__VA_ARGS__, NULL})

/* Every route with its Allow header (a vehicle route under a made-up id),
 * for the suites that sweep them all. */
struct hx_route {
    const char *path, *allow;
};
extern const struct hx_route HX_ROUTES[];
extern const size_t HX_NROUTES;

#endif
