/*
 * assets: the dashboard's files (HTML, JS, CSS, icon) as built into the
 * binary.  The Makefile bundles web/ with esbuild and scripts/embed-assets.py
 * writes build/gen/assets.c, which defines potholed_assets: "/" (the page)
 * and each file under "/assets/", whose name carries a hash of its content
 * so that it can be cached for good.  Everything is static and read-only.
 */
#ifndef POTHOLED_ASSETS_H
#define POTHOLED_ASSETS_H

#include <stddef.h>

struct ph_asset {
    const char *path;         /* "/" or "/assets/app.0123abcd.js"        */
    const char *content_type; /* "text/html; charset=utf-8", ...         */
    const char *body;         /* len bytes                               */
    size_t len;
    const char *etag; /* a strong entity-tag with its quotes        */
};

/* The table of build/gen/assets.c (absent from the test binary, whose
 * handlers get a table of their own). */
extern const struct ph_asset potholed_assets[];
extern const size_t potholed_nassets;

#endif
