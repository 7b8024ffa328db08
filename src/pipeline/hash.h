/*
 * hash: the content hash of a vehicle, its vehicle_id.
 *
 * The id is the SHA-256 (OpenSSL libcrypto EVP) of the built model in one
 * canonical binary form, so that the same vehicle written as quarter_car,
 * as rigid_body, as articulated or as matrices has the same id:
 *
 *   "potholed-vehicle-v1\0", n and m as 64-bit little-endian integers,
 *   M, Kbar, S_v, K_int (row-major) and l as IEEE-754 binary64
 *   little-endian (-0 written as +0), then one byte 0 (gravity DOFs unknown)
 *   or 1 followed by n bytes of 0/1 flags;
 *   and for a damped vehicle only (so an undamped vehicle's id is the one it
 *   always had): the byte 'D', one byte for the damping method (0 exact,
 *   1 modal), Cbar and Cint (row-major, binary64 as above).
 */
#ifndef POTHOLED_HASH_H
#define POTHOLED_HASH_H

#include "potholed/engine.h"

/* Writes the id (64 lowercase hex digits and a NUL) into id.  Returns PH_OK,
 * or PH_E_INTERNAL if libcrypto fails (id is then untouched). */
ph_status hash_vehicle(const struct ph_vehicle *v,
                       char id[PH_VEHICLE_ID_LEN + 1]);

/*
 * The SHA-256 of len bytes at p as 64 lowercase hex digits and a NUL (the
 * daemon's entity-tag of its embedded spec).  PH_OK, or PH_E_INTERNAL when
 * the digest is unavailable (out is then "").
 */
ph_status hash_bytes(const void *p, size_t len, char out[65]);

#endif
