/*
 * hash: canonical binary form of a vehicle and its SHA-256.  The bytes are
 * streamed into the digest in little-endian order whatever the host's, so an
 * id is the same on every machine.
 */
#include "pipeline/hash.h"

#include <openssl/evp.h>
#include <pthread.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

static const char TAG[] = "potholed-vehicle-v1"; /* hashed with its NUL */

/* The canonical bytes gather here and reach the digest a kilobyte at a
 * time: one EVP_DigestUpdate per number cost more than the hashing. */
struct sink {
    EVP_MD_CTX *md;
    bool started; /* the digest has been initialised (and fed) */
    size_t len;
    unsigned char buf[1024];
};

static EVP_MD *sha256;

static int sink_flush(struct sink *ctx)
{
    int ok = (ctx->started || EVP_DigestInit_ex(ctx->md, sha256, NULL)) &&
             (ctx->len == 0 || EVP_DigestUpdate(ctx->md, ctx->buf, ctx->len));

    ctx->started = true;
    ctx->len = 0;
    return ok;
}

/*
 * The ids of the last vehicles this thread hashed whose canonical form fits
 * in one sink buffer (a quarter car's is 135 bytes), by those bytes: the
 * same bytes have the same SHA-256, and a client that sends the same
 * vehicle request after request pays a comparison instead of the digest.
 */
#define MEMO_SLOTS 8
static _Thread_local struct memo {
    size_t len; /* 0: empty */
    unsigned char bytes[1024];
    char id[PH_VEHICLE_ID_LEN + 1];
} memo[MEMO_SLOTS];
static _Thread_local unsigned memo_next;

static const struct memo *memo_find(const unsigned char *b, size_t len)
{
    for (size_t i = 0; i < MEMO_SLOTS; i++)
        if (memo[i].len == len && memcmp(memo[i].bytes, b, len) == 0)
            return &memo[i];
    return NULL;
}

static void memo_put(const unsigned char *b, size_t len, const char *id)
{
    struct memo *m = &memo[memo_next++ % MEMO_SLOTS];

    m->len = len;
    memcpy(m->bytes, b, len);
    memcpy(m->id, id, sizeof(m->id));
}

static int put_bytes(struct sink *ctx, const void *p, size_t n)
{
    const unsigned char *b = p;

    while (n > 0) {
        size_t k = sizeof(ctx->buf) - ctx->len;

        if (k == 0) {
            if (!sink_flush(ctx))
                return 0;
            continue;
        }
        if (k > n)
            k = n;
        memcpy(ctx->buf + ctx->len, b, k);
        ctx->len += k;
        b += k;
        n -= k;
    }
    return 1;
}

static int put_u64(struct sink *ctx, uint64_t x)
{
    unsigned char b[8];

    for (int i = 0; i < 8; i++)
        b[i] = (unsigned char)(x >> (8 * i));
    return put_bytes(ctx, b, sizeof(b));
}

static int put_doubles(struct sink *ctx, const double *a, size_t count)
{
    for (size_t i = 0; i < count; i++) {
        double d = a[i] == 0.0 ? 0.0 : a[i]; /* -0 and +0 hash alike */
        uint64_t bits;
        unsigned char *b;

        memcpy(&bits, &d, sizeof(bits));
        if (sizeof(ctx->buf) - ctx->len < 8 && !sink_flush(ctx))
            return 0;
        b = ctx->buf + ctx->len; /* put_u64, straight into the sink */
        for (int k = 0; k < 8; k++)
            b[k] = (unsigned char)(bits >> (8 * k));
        ctx->len += 8;
    }
    return 1;
}

/*
 * The damping of a damped vehicle, after everything an undamped one hashes
 * (so an undamped vehicle keeps the id it always had): the byte 'D', the
 * method (0 exact, 1 modal: the cached decomposition differs), Cbar, Cint.
 */
static int put_damping(struct sink *ctx, const struct ph_vehicle *v)
{
    unsigned char tag[2] = {'D', v->method == PH_DAMPING_MODAL ? 1 : 0};

    return put_bytes(ctx, tag, sizeof(tag)) &&
           put_doubles(ctx, v->Cbar, v->n * v->n) &&
           put_doubles(ctx, v->Cint, v->m * v->m);
}

/*
 * OpenSSL 3 looks the algorithm up in its provider on every
 * EVP_DigestInit_ex(EVP_sha256()), and a new context takes a reference
 * to the fetched algorithm, an atomic on memory that every request
 * thread shares, and gives it back when it is freed.  So the algorithm is
 * fetched once, and each thread keeps one context for its life (freed by
 * the key's destructor when the thread ends).
 */
static pthread_key_t ctx_key;
static bool ctx_key_ok;
static pthread_once_t sha256_once = PTHREAD_ONCE_INIT;

static void free_ctx(void *ctx)
{
    EVP_MD_CTX_free(ctx);
}

static void fetch_sha256(void)
{
    sha256 = EVP_MD_fetch(NULL, "SHA256", NULL);
    ctx_key_ok = pthread_key_create(&ctx_key, free_ctx) == 0;
}

/* The calling thread's context, or NULL when none can be made. */
static EVP_MD_CTX *thread_ctx(void)
{
    EVP_MD_CTX *ctx;

    pthread_once(&sha256_once, fetch_sha256);
    if (sha256 == NULL || !ctx_key_ok)
        return NULL;
    ctx = pthread_getspecific(ctx_key);
    if (ctx == NULL) {
        ctx = EVP_MD_CTX_new();
        if (ctx != NULL && pthread_setspecific(ctx_key, ctx) != 0) {
            EVP_MD_CTX_free(ctx);
            ctx = NULL;
        }
    }
    return ctx;
}

/* md (len bytes) as hex digits into out (2 len + 1 bytes). */
static void to_hex(const unsigned char *md, unsigned int len, char *out)
{
    static const char hex[] = "0123456789abcdef";

    for (unsigned int i = 0; i < len; i++) {
        out[2 * i] = hex[md[i] >> 4];
        out[2 * i + 1] = hex[md[i] & 15];
    }
    out[2 * len] = '\0';
}

ph_status hash_bytes(const void *p, size_t len, char out[65])
{
    EVP_MD_CTX *ctx = thread_ctx();
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int n = 0;

    out[0] = '\0';
    if (ctx == NULL || !EVP_DigestInit_ex(ctx, sha256, NULL) ||
        !EVP_DigestUpdate(ctx, p, len) || !EVP_DigestFinal_ex(ctx, md, &n) ||
        n != 32)
        return PH_E_INTERNAL;
    to_hex(md, n, out);
    return PH_OK;
}

ph_status hash_vehicle(const struct ph_vehicle *v,
                       char id[PH_VEHICLE_ID_LEN + 1])
{
    struct sink sink, *ctx = &sink;
    unsigned char md[EVP_MAX_MD_SIZE], flag = v->gravity != NULL;
    unsigned char small[sizeof(sink.buf)];
    unsigned int len = 0;
    size_t n = v->n, m = v->m, small_len = 0;
    int ok;

    sink.md = thread_ctx();
    sink.started = false;
    sink.len = 0;
    if (sink.md == NULL)
        return PH_E_INTERNAL;
    ok = put_bytes(ctx, TAG, sizeof(TAG)) && put_u64(ctx, n) &&
         put_u64(ctx, m) && put_doubles(ctx, v->M, n * n) &&
         put_doubles(ctx, v->Kbar, n * n) && put_doubles(ctx, v->Sv, m * n) &&
         put_doubles(ctx, v->Kint, m * m) && put_doubles(ctx, v->l, m) &&
         put_bytes(ctx, &flag, 1) && (!flag || put_bytes(ctx, v->gravity, n)) &&
         (!vehicle_is_damped(v) || put_damping(ctx, v));
    if (!ok)
        return PH_E_INTERNAL;
    if (!sink.started) {
        /* The whole form is in the buffer: perhaps hashed already. */
        const struct memo *hit = memo_find(sink.buf, sink.len);
        size_t bytes = sink.len;

        if (hit != NULL) {
            memcpy(id, hit->id, PH_VEHICLE_ID_LEN + 1);
            return PH_OK;
        }
        memcpy(small, sink.buf, bytes);
        small_len = bytes;
    }
    ok = sink_flush(ctx) && EVP_DigestFinal_ex(sink.md, md, &len);
    if (!ok || len != PH_VEHICLE_ID_LEN / 2)
        return PH_E_INTERNAL;
    to_hex(md, len, id);
    if (small_len > 0)
        memo_put(small, small_len, id);
    return PH_OK;
}
