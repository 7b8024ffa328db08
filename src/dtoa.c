/*
 * dtoa: Grisu2 (Loitsch, "Printing floating-point numbers quickly and
 * accurately with integers", PLDI 2010), written for potholed.
 *
 * A double v = f * 2^e has neighbours v- and v+; every real strictly
 * between the boundaries m- = (v- + v) / 2 and m+ = (v + v+) / 2 reads back
 * as v.  We scale v, m- and m+ by a cached power of ten c ~ 10^k, chosen so
 * that the product's binary exponent lies in [-60, -32], with 64-bit
 * fixed-point arithmetic.  Each product is within one unit (ulp) of the
 * exact one, so we narrow the interval by one unit on each side: M- =
 * m- * c + 1 and M+ = m+ * c - 1 are strictly inside the exact scaled
 * interval.  We then print the digits of M+ until what is left (M+ minus
 * the digits so far) is at most M+ - M-: the digits are the shortest
 * within [M-, M+] at that precision, hence inside the exact interval and a
 * round-trip.  Finally the last digit is moved towards v while it stays in
 * [M-, M+] (grisu_round) so the text is the closest of its length.
 *
 * Narrowing costs the shortest representation for a tiny fraction of
 * doubles (one digit more, never a wrong value).
 */
#include "potholed/dtoa.h"

#include <stdint.h>
#include <string.h>

__extension__ typedef unsigned __int128 u128;

/* f * 2^e with a 64-bit f. */
struct diyfp {
    uint64_t f;
    int e;
};

/* Normalised 10^k = f * 2^e, f rounded to nearest, k = -348 .. 340 step 8
 * (87 entries; generated with exact rational arithmetic). */
struct cached {
    uint64_t f;
    int e;
    int k;
};

static const struct cached POWERS[] = {
    {0xFA8FD5A0081C0288ULL, -1220, -348}, {0xBAAEE17FA23EBF76ULL, -1193, -340},
    {0x8B16FB203055AC76ULL, -1166, -332}, {0xCF42894A5DCE35EAULL, -1140, -324},
    {0x9A6BB0AA55653B2DULL, -1113, -316}, {0xE61ACF033D1A45DFULL, -1087, -308},
    {0xAB70FE17C79AC6CAULL, -1060, -300}, {0xFF77B1FCBEBCDC4FULL, -1034, -292},
    {0xBE5691EF416BD60CULL, -1007, -284}, {0x8DD01FAD907FFC3CULL, -980, -276},
    {0xD3515C2831559A83ULL, -954, -268},  {0x9D71AC8FADA6C9B5ULL, -927, -260},
    {0xEA9C227723EE8BCBULL, -901, -252},  {0xAECC49914078536DULL, -874, -244},
    {0x823C12795DB6CE57ULL, -847, -236},  {0xC21094364DFB5637ULL, -821, -228},
    {0x9096EA6F3848984FULL, -794, -220},  {0xD77485CB25823AC7ULL, -768, -212},
    {0xA086CFCD97BF97F4ULL, -741, -204},  {0xEF340A98172AACE5ULL, -715, -196},
    {0xB23867FB2A35B28EULL, -688, -188},  {0x84C8D4DFD2C63F3BULL, -661, -180},
    {0xC5DD44271AD3CDBAULL, -635, -172},  {0x936B9FCEBB25C996ULL, -608, -164},
    {0xDBAC6C247D62A584ULL, -582, -156},  {0xA3AB66580D5FDAF6ULL, -555, -148},
    {0xF3E2F893DEC3F126ULL, -529, -140},  {0xB5B5ADA8AAFF80B8ULL, -502, -132},
    {0x87625F056C7C4A8BULL, -475, -124},  {0xC9BCFF6034C13053ULL, -449, -116},
    {0x964E858C91BA2655ULL, -422, -108},  {0xDFF9772470297EBDULL, -396, -100},
    {0xA6DFBD9FB8E5B88FULL, -369, -92},   {0xF8A95FCF88747D94ULL, -343, -84},
    {0xB94470938FA89BCFULL, -316, -76},   {0x8A08F0F8BF0F156BULL, -289, -68},
    {0xCDB02555653131B6ULL, -263, -60},   {0x993FE2C6D07B7FACULL, -236, -52},
    {0xE45C10C42A2B3B06ULL, -210, -44},   {0xAA242499697392D3ULL, -183, -36},
    {0xFD87B5F28300CA0EULL, -157, -28},   {0xBCE5086492111AEBULL, -130, -20},
    {0x8CBCCC096F5088CCULL, -103, -12},   {0xD1B71758E219652CULL, -77, -4},
    {0x9C40000000000000ULL, -50, 4},      {0xE8D4A51000000000ULL, -24, 12},
    {0xAD78EBC5AC620000ULL, 3, 20},       {0x813F3978F8940984ULL, 30, 28},
    {0xC097CE7BC90715B3ULL, 56, 36},      {0x8F7E32CE7BEA5C70ULL, 83, 44},
    {0xD5D238A4ABE98068ULL, 109, 52},     {0x9F4F2726179A2245ULL, 136, 60},
    {0xED63A231D4C4FB27ULL, 162, 68},     {0xB0DE65388CC8ADA8ULL, 189, 76},
    {0x83C7088E1AAB65DBULL, 216, 84},     {0xC45D1DF942711D9AULL, 242, 92},
    {0x924D692CA61BE758ULL, 269, 100},    {0xDA01EE641A708DEAULL, 295, 108},
    {0xA26DA3999AEF774AULL, 322, 116},    {0xF209787BB47D6B85ULL, 348, 124},
    {0xB454E4A179DD1877ULL, 375, 132},    {0x865B86925B9BC5C2ULL, 402, 140},
    {0xC83553C5C8965D3DULL, 428, 148},    {0x952AB45CFA97A0B3ULL, 455, 156},
    {0xDE469FBD99A05FE3ULL, 481, 164},    {0xA59BC234DB398C25ULL, 508, 172},
    {0xF6C69A72A3989F5CULL, 534, 180},    {0xB7DCBF5354E9BECEULL, 561, 188},
    {0x88FCF317F22241E2ULL, 588, 196},    {0xCC20CE9BD35C78A5ULL, 614, 204},
    {0x98165AF37B2153DFULL, 641, 212},    {0xE2A0B5DC971F303AULL, 667, 220},
    {0xA8D9D1535CE3B396ULL, 694, 228},    {0xFB9B7CD9A4A7443CULL, 720, 236},
    {0xBB764C4CA7A44410ULL, 747, 244},    {0x8BAB8EEFB6409C1AULL, 774, 252},
    {0xD01FEF10A657842CULL, 800, 260},    {0x9B10A4E5E9913129ULL, 827, 268},
    {0xE7109BFBA19C0C9DULL, 853, 276},    {0xAC2820D9623BF429ULL, 880, 284},
    {0x80444B5E7AA7CF85ULL, 907, 292},    {0xBF21E44003ACDD2DULL, 933, 300},
    {0x8E679C2F5E44FF8FULL, 960, 308},    {0xD433179D9C8CB841ULL, 986, 316},
    {0x9E19DB92B4E31BA9ULL, 1013, 324},   {0xEB96BF6EBADF77D9ULL, 1039, 332},
    {0xAF87023B9BF0EE6BULL, 1066, 340},
};

#define NPOWERS    (sizeof(POWERS) / sizeof(POWERS[0]))
#define FIRST_K    (-348)
#define K_STEP     8
#define ALPHA      (-60)
#define GAMMA      (-32)
#define HIDDEN_BIT (UINT64_C(1) << 52)

/* x * y rounded to 64 bits (the high half, rounded half up). */
static struct diyfp mul(struct diyfp x, struct diyfp y)
{
    u128 p = (u128)x.f * y.f;
    uint64_t hi = (uint64_t)(p >> 64), lo = (uint64_t)p;
    struct diyfp r = {hi + (lo >> 63), x.e + y.e + 64};

    return r;
}

static struct diyfp normalize(struct diyfp x)
{
    int s = __builtin_clzll(x.f);
    struct diyfp r = {x.f << s, x.e - s};

    return r;
}

/* The cached power whose product with 2^e has an exponent in
 * [ALPHA, GAMMA] (e + c.e + 64). */
static const struct cached *cached_power(int e)
{
    /* k ~ ceil((ALPHA - e - 1) * log10(2)), then the table entry at or
     * above it; the loops only correct a rounding of the estimate. */
    int k = (int)((int64_t)(ALPHA - e - 1) * 78913 / 262144);
    int i = (k - FIRST_K + K_STEP - 1) / K_STEP;

    if (i < 0)
        i = 0;
    if (i >= (int)NPOWERS)
        i = (int)NPOWERS - 1;
    while (i + 1 < (int)NPOWERS && e + POWERS[i].e + 64 < ALPHA)
        i++;
    while (i > 0 && e + POWERS[i].e + 64 > GAMMA)
        i--;
    return &POWERS[i];
}

/*
 * Moves the last digit down towards w while the digits stay at least M-
 * and get closer to w.  dist = M+ - w, delta = M+ - M-, rest = M+ - digits,
 * ten_k = one unit of the last digit, all in the same fixed-point unit.
 */
static void grisu_round(char *buf, size_t len, uint64_t dist, uint64_t delta,
                        uint64_t rest, uint64_t ten_k)
{
    while (rest < dist && delta - rest >= ten_k &&
           (rest + ten_k < dist || dist - rest > rest + ten_k - dist)) {
        buf[len - 1]--;
        rest += ten_k;
    }
}

static const uint32_t POW10_32[] = {
    1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000, 1000000000};

/*
 * The digits of mp (= M+) into buf, stopping once within delta; *k gets
 * the decimal exponent of the last digit added to it.  w is the scaled v.
 */
static size_t gen_digits(char *buf, int *k, struct diyfp w, struct diyfp mp,
                         uint64_t delta)
{
    int shift = -mp.e; /* 32 .. 60 */
    uint64_t one = UINT64_C(1) << shift, mask = one - 1;
    uint32_t p1 = (uint32_t)(mp.f >> shift);
    uint64_t p2 = mp.f & mask, dist = mp.f - w.f;
    size_t len = 0;
    uint32_t rem[10], q = p1;
    char d[10];
    int n;

    /* The n digits of p1, found least significant first by division by
     * the constant 10 (a multiplication; a division by POW10_32[i] is a
     * real divide, and took a third of the time), with rem[i] = p1 mod
     * 10^i, the part left after the digit above it. */
    n = 0;
    rem[0] = 0;
    do {
        d[n] = (char)('0' + q % 10);
        q /= 10;
        if (n + 1 < 10)
            rem[n + 1] = rem[n] + (uint32_t)(d[n] - '0') * POW10_32[n];
        n++;
    } while (q != 0);
    /* The integral part, most significant digit first. */
    while (n > 0) {
        uint64_t rest;

        n--;
        buf[len++] = d[n];
        rest = ((uint64_t)rem[n] << shift) + p2;
        if (rest <= delta) {
            *k += n;
            grisu_round(buf, len, dist, delta, rest,
                        (uint64_t)POW10_32[n] << shift);
            return len;
        }
    }
    /* The fractional part, one digit at a time. */
    for (;;) {
        p2 *= 10;
        delta *= 10;
        dist *= 10;
        buf[len++] = (char)('0' + (p2 >> shift));
        p2 &= mask;
        n--;
        if (p2 <= delta) {
            *k += n;
            grisu_round(buf, len, dist, delta, p2, one);
            return len;
        }
    }
}

/* The digits of the positive finite double of bits into buf (at most 17)
 * and their decimal exponent: v = digits * 10^*k. */
static size_t grisu2(uint64_t bits, char *buf, int *k)
{
    uint64_t frac = bits & (HIDDEN_BIT - 1);
    int bexp = (int)(bits >> 52);
    struct diyfp v, mp, mm, w, c;
    const struct cached *cp;
    uint64_t lo, hi;

    if (bexp == 0) {
        v.f = frac;
        v.e = 1 - 1075;
    } else {
        v.f = frac | HIDDEN_BIT;
        v.e = bexp - 1075;
    }
    /* Boundaries: m+ = (2f + 1) 2^(e-1); m- the same unless v is a power
     * of two above the smallest normal, whose lower neighbour is closer. */
    mp.f = (v.f << 1) + 1;
    mp.e = v.e - 1;
    mp = normalize(mp);
    if (v.f == HIDDEN_BIT && bexp > 1) {
        mm.f = (v.f << 2) - 1;
        mm.e = v.e - 2;
    } else {
        mm.f = (v.f << 1) - 1;
        mm.e = v.e - 1;
    }
    mm.f <<= mm.e - mp.e;
    mm.e = mp.e;
    w = normalize(v); /* same exponent as mp */

    cp = cached_power(mp.e);
    c.f = cp->f;
    c.e = cp->e;
    w = mul(w, c);
    mp = mul(mp, c);
    mm = mul(mm, c);
    lo = mm.f + 1;
    hi = mp.f - 1;
    mp.f = hi;
    *k = -cp->k;
    return gen_digits(buf, k, w, mp, hi - lo);
}

/* The decimal of a (0 .. 999) into p; returns the bytes written. */
static size_t exponent_digits(char *p, unsigned a)
{
    if (a >= 100) {
        p[0] = (char)('0' + a / 100);
        p[1] = (char)('0' + a / 10 % 10);
        p[2] = (char)('0' + a % 10);
        return 3;
    }
    if (a >= 10) {
        p[0] = (char)('0' + a / 10);
        p[1] = (char)('0' + a % 10);
        return 2;
    }
    p[0] = (char)('0' + a);
    return 1;
}

size_t dtoa_format(double x, char out[DTOA_BUFSIZE])
{
    uint64_t bits;
    char digits[24], *p = out;
    size_t len;
    int k, e10;

    memcpy(&bits, &x, sizeof(bits));
    if ((bits >> 52 & 0x7FF) == 0x7FF) {
        out[0] = '\0';
        return 0;
    }
    if (bits >> 63)
        *p++ = '-';
    bits &= ~(UINT64_C(1) << 63);
    if (bits == 0) {
        memcpy(p, "0.0", 4);
        return (size_t)(p - out) + 3;
    }
    len = grisu2(bits, digits, &k);
    while (len > 1 && digits[len - 1] == '0') { /* never, but cheap */
        len--;
        k++;
    }
    e10 = (int)len + k - 1; /* v = d.ddd * 10^e10 */
    if (e10 >= -4 && e10 < 17) {
        if (k >= 0) { /* integral: digits, zeros, ".0" */
            memcpy(p, digits, len);
            p += len;
            memset(p, '0', (size_t)k);
            p += k;
            memcpy(p, ".0", 2);
            p += 2;
        } else if (e10 >= 0) { /* ddd.ddd */
            size_t ip = (size_t)e10 + 1;

            memcpy(p, digits, ip);
            p += ip;
            *p++ = '.';
            memcpy(p, digits + ip, len - ip);
            p += len - ip;
        } else { /* 0.000ddd */
            size_t z = (size_t)(-e10 - 1);

            memcpy(p, "0.", 2);
            p += 2;
            memset(p, '0', z);
            p += z;
            memcpy(p, digits, len);
            p += len;
        }
    } else {
        *p++ = digits[0];
        if (len > 1) {
            *p++ = '.';
            memcpy(p, digits + 1, len - 1);
            p += len - 1;
        }
        *p++ = 'e';
        if (e10 < 0) {
            *p++ = '-';
            e10 = -e10;
        }
        p += exponent_digits(p, (unsigned)e10);
    }
    *p = '\0';
    return (size_t)(p - out);
}
