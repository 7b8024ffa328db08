// lib: what every case of the browser tests shares: the arguments, a page
// with its watchers (console errors, failed requests, other origins), the
// API called from here, and readers of the page's plots and fields.

import { createRequire } from 'node:module';
import { readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { join } from 'node:path';

export const require = createRequire(new URL('../../tools/package.json', import.meta.url));
export const { chromium } = require('playwright-core');
export const SRC = new URL('../../', import.meta.url).pathname;

export function args() {
  const a = { cases: [] };
  const v = process.argv.slice(2);
  for (let i = 0; i < v.length; i++) {
    if (v[i] === '--base') a.base = v[++i];
    else if (v[i] === '--out') a.out = v[++i];
    else if (v[i] === '--report') a.report = v[++i];
    else if (v[i] === '--cases') a.cases = v[++i].split(',').filter(Boolean);
    else if (v[i] === '--auth-base') a.authBase = v[++i];
    else if (v[i] === '--token') a.token = v[++i];
    else throw new Error(`unknown argument ${v[i]}`);
  }
  if (!a.base || !a.out || !a.cases.length) throw new Error('need --base, --out and --cases');
  return a;
}
export const opt = args();
// The daemon the current case uses (the case "token" switches it).
export const target = { origin: new URL(opt.base).origin };
mkdirSync(opt.out, { recursive: true });

export class Failure extends Error {}
export function check(cond, msg) {
  if (!cond) throw new Failure(msg);
}
export function near(a, b, rel) {
  return Math.abs(a - b) <= rel * Math.max(Math.abs(a), Math.abs(b));
}

// The API, from here.
export async function api(path, body, accept) {
  const r = await fetch(target.origin + path, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', ...(accept ? { Accept: accept } : {}) },
    body: JSON.stringify(body),
  });
  const text = await r.text();
  return { status: r.status, type: r.headers.get('content-type'), text, json: /json/.test(r.headers.get('content-type') ?? '') ? JSON.parse(text) : null };
}

// A page with its watchers.  expectStatus: statuses the case provokes.
export let context = null;
export async function open(browser, { expectStatus = [] } = {}) {
  // One context for every case (a new one costs seconds), a page each.
  context ??= await browser.newContext({ viewport: { width: 1300, height: 1000 }, acceptDownloads: true });
  const page = await context.newPage();
  const ctx = { close: () => page.close() };
  const w = { errors: [], posts: [] };
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    // Chromium logs every HTTP error status as a console error: the ones
    // a case provokes on purpose are not faults of the page.
    const expected = expectStatus.some((s) => m.text().includes(`status of ${s}`));
    if (!expected) w.errors.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => w.errors.push(`exception: ${e.message}`));
  page.on('requestfailed', (r) => w.errors.push(`failed request: ${r.method()} ${r.url()} ${r.failure()?.errorText}`));
  page.on('response', (r) => {
    if (r.status() >= 400 && !expectStatus.includes(r.status())) w.errors.push(`HTTP ${r.status()} for ${r.request().method()} ${r.url()}`);
  });
  await page.route('**/*', (route) => {
    const u = new URL(route.request().url());
    if (u.origin !== target.origin && u.protocol !== 'blob:' && u.protocol !== 'data:') {
      w.errors.push(`request to another origin: ${route.request().url()}`);
      return route.abort();
    }
    return route.fallback();
  });
  page.on('request', (r) => {
    if (r.method() === 'POST') w.posts.push({ path: new URL(r.url()).pathname, body: JSON.parse(r.postData() ?? 'null'), accept: r.headers().accept });
  });
  return { ctx, page, w };
}

export async function settled(page, after) {
  await page.waitForFunction((g) => {
    const s = document.body.dataset.state;
    return (s === 'done' || s === 'error') && Number(document.getElementById('results').dataset.generation ?? 0) > g;
  }, after, { timeout: 20000 });
  return page.evaluate(() => document.body.dataset.state);
}
export const generation = (page) => page.evaluate(() => Number(document.getElementById('results').dataset.generation ?? 0));

export async function load(page) {
  const resp = await page.goto(opt.base + '/');
  const st = await settled(page, 0);
  return { resp, st };
}

// What plot name holds: x, each series' label and values, the marker index.
export const plotData = (page, name) => page.evaluate((n) => {
  const e = window.potholed.plotted[n];
  if (!e) return null;
  return {
    x: e.u.data[0], ys: e.u.data.slice(1), markerIndex: e.markerIndex,
    labels: e.u.series.slice(1).map((s) => s.label), dash: e.u.series.slice(1).map((s) => !!s.dash),
    xLabel: e.spec.xLabel, yLabel: e.spec.yLabel, title: e.spec.title, vlines: e.spec.vlines ?? [], shaded: e.shaded ?? [],
    drawn: !!e.root.querySelector('canvas') && e.root.querySelector('canvas').width > 0,
  };
}, name);

// The plot index of API grid point k, past the marker if it was inserted.
export function at(pd, apiX, k) {
  const i = pd.markerIndex !== null && pd.x.length > apiX.length && k >= pd.markerIndex ? k + 1 : k;
  return i;
}

// The curves of the Curves tab against the API's curves of response res
// (vehicle name) for request req: Phi_j once ("phi"), and per contact the
// coefficients against the width, alpha_j and the coefficients against
// speed, at sampled grid points and at the marker.  The page draws the
// width axis as b = (b/v) v (width "b", its default) or b/v ("bv"), and
// speeds in its unit (speedFactor 3.6 for km/h).
export async function checkPlots(page, res, name, { bv = true, width = 'b', speedFactor = 1, speed = res.speed } = {}) {
  const c = res.curves;
  const toX = { b_over_v: (x) => (width === 'b' ? x * speed : x), speed: (x) => (speedFactor === 1 ? x : x * speedFactor) };
  const kinds = [
    ['phi', 'b_over_v', (h) => c.phi[h], (hm) => hm.phi],
    ['coef-bv', 'b_over_v', (h, p) => c.coefficients_vs_b_over_v[h][p], (hm, p) => hm.coefficients[p]],
    ['alpha', 'speed', (h, p) => c.alpha[h][p], (hm, p) => hm.alpha[p]],
    ['coef-speed', 'speed', (h, p) => c.coefficients_vs_speed[h][p], (hm, p) => hm.coefficients[p]],
  ].filter(([, grid]) => bv || grid === 'speed');
  let compared = 0;
  for (let p = 0; p < res.contacts; p++) {
    for (const [kind, grid, curve, marker] of kinds) {
      // Phi_j is the same at every contact: drawn once.
      if (kind === 'phi' && p > 0) continue;
      const pname = kind === 'phi' ? 'phi' : `c${p + 1}-${kind}`;
      const pd = await plotData(page, pname);
      check(pd, `plot ${pname} is missing`);
      check(pd.drawn, `plot ${pname} has no canvas`);
      const apiX = c[grid];
      const samples = [0, Math.floor(apiX.length / 3), Math.floor((2 * apiX.length) / 3), apiX.length - 1];
      res.harmonics.forEach((hm, h) => {
        const s = pd.labels.findIndex((l) => l.startsWith(`${name} h${h + 1} `));
        check(s >= 0, `${pname}: no series for ${name} h${h + 1} (series: ${pd.labels.join('; ')})`);
        for (const k of samples) {
          const i = at(pd, apiX, k);
          check(pd.x[i] === toX[grid](apiX[k]), `${pname}: x[${i}] = ${pd.x[i]}, the API's ${grid}[${k}] = ${apiX[k]} (${toX[grid](apiX[k])} on this axis)`);
          check(pd.ys[s][i] === curve(h, p)[k], `${pname} ${name} h${h + 1} at ${grid} ${apiX[k]}: plotted ${pd.ys[s][i]}, the API says ${curve(h, p)[k]}`);
          compared++;
        }
        check(pd.markerIndex !== null, `${pname}: no marker`);
        const mv = pd.ys[s][pd.markerIndex];
        if (pd.x.length > apiX.length) check(mv === marker(hm, p), `${pname} ${name} h${h + 1}: marker at ${mv}, the API's harmonic says ${marker(hm, p)}`);
        else check(near(mv, marker(hm, p), 1e-9), `${pname}: marker on the grid at ${mv}, the harmonic says ${marker(hm, p)}`);
      });
    }
  }
  return compared;
}

// The visible controls inside scope (a selector) that have no label and
// no name of their own: their HTML, [] when every one is labelled.
export const unlabelled = (page, scope = 'body') => page.evaluate((sc) => [...document.querySelectorAll(`${sc} input, ${sc} select, ${sc} textarea, ${sc} button`)]
  .filter((el) => !el.closest('[hidden]'))
  .filter((el) => {
    if (el.tagName === 'BUTTON') return !(el.textContent.trim() || el.getAttribute('aria-label'));
    return !(el.labels?.length || el.getAttribute('aria-label') || el.getAttribute('aria-labelledby'));
  }).map((el) => el.outerHTML.slice(0, 80)), scope);

// Chooses preset key for vehicle A and waits for the page to compute it:
// the page's state, 'done' or 'error'.
export async function choosePreset(page, key) {
  const g = await generation(page);
  await page.selectOption('[data-test="preset-A"]', key);
  return settled(page, g);
}

// Shows the result tab name (overview, loads, spectrum, curves, bridge,
// study) by a click, as a person would.
export async function showTab(page, name) {
  await page.click(`[data-tab="${name}"]`);
  await page.waitForFunction((n) => !document.querySelector(`[data-panel="${n}"]`).hidden, name);
}

// The document is no wider than the window, and no table or figure sticks
// out of its panel: [] when all is well, else what overflows.
export const overflow = (page) => page.evaluate(() => {
  const out = [];
  const de = document.documentElement;
  if (de.scrollWidth > window.innerWidth) out.push(`the document is ${de.scrollWidth} px wide in ${window.innerWidth}`);
  for (const panel of document.querySelectorAll('.panel:not([hidden]), #scenario')) {
    const right = panel.getBoundingClientRect().right + 1;
    for (const el of panel.querySelectorAll('table, figure, .table-box, fieldset')) {
      if (el.closest('[hidden]') || el.closest('.scroll, .axles-box')) continue;
      const r = el.getBoundingClientRect();
      if (r.width > 0 && r.right > right) out.push(`${el.tagName.toLowerCase()}${el.dataset.table ? `[${el.dataset.table}]` : ''}${el.dataset.plot ? `[${el.dataset.plot}]` : ''} in ${panel.id} ends at ${Math.round(r.right)} px, its panel at ${Math.round(right)}`);
    }
  }
  return out;
});

// The read-out of series s (1-based, uPlot's legend) of plot name.
export const readout = (page, name, s) => page.evaluate(([n, i]) => {
  const rows = window.potholed.plotted[n].root.querySelectorAll('.u-legend .u-series');
  return rows[i]?.querySelector('.u-value')?.textContent;
}, [name, s]);

// The text by the field labelled label inside scope (aria-describedby).
export async function fieldError(page, scope, label) {
  const input = page.locator(scope).getByLabel(new RegExp(`^${label}`)).first();
  const ids = (await input.getAttribute('aria-describedby')) ?? '';
  const texts = [];
  for (const id of ids.split(/\s+/).filter(Boolean)) texts.push(await page.locator(`#${id}`).textContent());
  return { text: texts.join(' '), invalid: await input.getAttribute('aria-invalid') };
}

export function lastPost(w, path) {
  const all = w.posts.filter((p) => p.path === path);
  return all.at(-1)?.body;
}

export const paper = JSON.parse(readFileSync(join(SRC, 'tests/data/paper.json'), 'utf8'));
export const paperCase = (prefix) => paper.cases.find((c) => c.name.startsWith(prefix)).vehicle;

