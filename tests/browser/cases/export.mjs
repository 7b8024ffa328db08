// The exports: the plots of the page as PNG (a valid file, the figure's
// size, not blank), SVG (valid XML, the title and axis labels, every
// point and band where uPlot draws it, on linear and log axes) and CSV
// (the plotted numbers, exactly), and every table as CSV (the cells of
// the table).  Every plot of one scenario, and of two more what they add.

import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import zlib from 'node:zlib';
import { opt, check, open, settled, generation, load } from '../lib.mjs';

const TABS = ['overview', 'loads', 'spectrum', 'curves'];

// ---- files, read in node ----------------------------------------------------

// CRC-32 of PNG (ISO 3309), for a Node without zlib.crc32.
const CRC_TABLE = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
function crc32(buf) {
  if (zlib.crc32) return zlib.crc32(buf) >>> 0;
  let c = 0xffffffff;
  for (const b of buf) c = CRC_TABLE[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

// A PNG file checked chunk by chunk: {width, height, rowsDiffer, ink}.
function checkPng(buf, what) {
  const sig = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  check(buf.length > 8 && buf.subarray(0, 8).equals(sig), `${what}: no PNG signature`);
  let off = 8;
  const chunks = [];
  while (off < buf.length) {
    check(off + 12 <= buf.length, `${what}: a chunk runs past the end of the file at ${off}`);
    const len = buf.readUInt32BE(off);
    const type = buf.subarray(off + 4, off + 8).toString('latin1');
    check(off + 12 + len <= buf.length, `${what}: chunk ${type} runs past the end of the file`);
    const crc = buf.readUInt32BE(off + 8 + len);
    const want = crc32(buf.subarray(off + 4, off + 8 + len));
    check(crc === want, `${what}: chunk ${type} has CRC ${crc.toString(16)}, its bytes give ${want.toString(16)}`);
    chunks.push({ type, data: buf.subarray(off + 8, off + 8 + len) });
    off += 12 + len;
  }
  check(chunks[0]?.type === 'IHDR', `${what}: the first chunk is ${chunks[0]?.type}, not IHDR`);
  check(chunks.at(-1).type === 'IEND', `${what}: the last chunk is ${chunks.at(-1).type}, not IEND`);
  const ih = chunks[0].data;
  const width = ih.readUInt32BE(0);
  const height = ih.readUInt32BE(4);
  const depth = ih[8];
  const colour = ih[9];
  check(width > 0 && height > 0, `${what}: IHDR says ${width} x ${height}`);
  check(ih[12] === 0, `${what}: interlaced PNG (method ${ih[12]}), not what a canvas writes`);
  const channels = { 0: 1, 2: 3, 3: 1, 4: 2, 6: 4 }[colour];
  check(channels, `${what}: colour type ${colour}`);
  const bpp = Math.max(1, (channels * depth) / 8);
  const stride = Math.ceil((width * channels * depth) / 8);
  const raw = zlib.inflateSync(Buffer.concat(chunks.filter((c) => c.type === 'IDAT').map((c) => c.data)));
  check(raw.length === height * (1 + stride), `${what}: the IDAT data inflate to ${raw.length} bytes, ${height} rows of 1 + ${stride} bytes are ${height * (1 + stride)}`);
  // Undo the row filters, to look at the pixels.
  const rows = [];
  let prev = Buffer.alloc(stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (1 + stride)];
    const line = Buffer.from(raw.subarray(y * (1 + stride) + 1, (y + 1) * (1 + stride)));
    for (let i = 0; i < stride; i++) {
      const a = i >= bpp ? line[i - bpp] : 0;
      const b = prev[i];
      const c = i >= bpp ? prev[i - bpp] : 0;
      let p;
      if (f === 0) p = 0;
      else if (f === 1) p = a;
      else if (f === 2) p = b;
      else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) {
        const pa = Math.abs(b - c);
        const pb = Math.abs(a - c);
        const pc = Math.abs(a + b - 2 * c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      } else check(false, `${what}: row ${y} has filter ${f}`);
      line[i] = (line[i] + p) & 0xff;
    }
    rows.push(line);
    prev = line;
  }
  const distinct = new Set(rows.map((r) => r.toString('base64'))).size;
  // Pixels that are not white (nor transparent): the ink of the picture.
  let ink = 0;
  if (depth === 8 && (colour === 6 || colour === 2)) {
    for (const r of rows) {
      for (let i = 0; i < r.length; i += channels) {
        if ((channels === 3 || r[i + 3] > 0) && (r[i] < 200 || r[i + 1] < 200 || r[i + 2] < 200)) ink++;
      }
    }
  }
  return { width, height, distinctRows: distinct, ink, pixels: width * height };
}

// RFC 4180: records of fields, quoted fields with "" and line breaks.
export function parseCsv(text) {
  const out = [];
  let rec = [];
  let f = '';
  let i = 0;
  let quoted = false;
  check(text.endsWith('\r\n'), 'the CSV does not end with CRLF');
  while (i < text.length) {
    const c = text[i];
    if (quoted) {
      if (c === '"' && text[i + 1] === '"') {
        f += '"';
        i += 2;
      } else if (c === '"') {
        quoted = false;
        i++;
      } else {
        f += c;
        i++;
      }
    } else if (c === '"' && f === '') {
      quoted = true;
      i++;
    } else if (c === ',') {
      rec.push(f);
      f = '';
      i++;
    } else if (c === '\r' && text[i + 1] === '\n') {
      rec.push(f);
      out.push(rec);
      rec = [];
      f = '';
      i += 2;
    } else {
      check(c !== '\n' && c !== '\r' && c !== '"', `CSV: a bare ${JSON.stringify(c)} at ${i} outside quotes`);
      f += c;
      i++;
    }
  }
  check(!quoted && rec.length === 0 && f === '', 'CSV: the last record is not ended');
  return out;
}

// ---- the page -------------------------------------------------------------

// Clicks every tab whose plots the test exports, so they are drawn.
async function showPanels(page) {
  for (const t of TABS) {
    const tab = page.locator(`[data-tab="${t}"]`);
    if (await tab.count()) await tab.click();
  }
}

// Sample figures of every kind plots.js draws (curves with a marker, a
// band, shaded stretches below zero, dashes; stems with marks), made of
// the API's numbers of the last scenario, in the Curves panel: they cover
// the kinds of plot the panels do not draw yet.
const addSamples = (page) => page.evaluate(() => {
  const P = window.potholed;
  const { plot } = P.exportApi;
  const runs = P.ctx.last?.runs ?? [];
  if (!runs.length) return 0;
  const box = document.createElement('div');
  box.className = 'export-samples';
  (document.getElementById('panel-curves') ?? document.body).append(box);
  const DASH = [null, [6, 4], [2, 3], [10, 3, 2, 3], [1, 5]];
  const r0 = runs[0].res;
  const bv = r0.curves.b_over_v;
  const curves = [];
  runs.forEach((run, k) => run.res.harmonics.forEach((hm, j) => curves.push({
    label: `${run.name} h${j + 1} "C", contact 1`, y: run.res.curves.coefficients_vs_b_over_v[j][0],
    marker: hm.coefficients[0], color: j, dash: DASH[k],
  })));
  // The band: the largest and smallest coefficient of vehicle 1 at each b/v.
  const c0 = r0.curves.coefficients_vs_b_over_v.map((h) => h[0]);
  const hi = bv.map((_, i) => Math.max(...c0.map((c) => c[i])));
  const lo = bv.map((_, i) => Math.min(...c0.map((c) => c[i])));
  const markerX = runs[0].body.b_over_v ?? r0.harmonics[0].gamma / r0.harmonics[0].frequency_hz;
  // A curve with stretches below zero, shaded: C_1 less its mean.
  const mean = c0[0].reduce((a, b) => a + b, 0) / c0[0].length;
  curves.push({ label: `${runs[0].name} h1 C less its mean`, y: c0[0].map((v) => v - mean), marker: r0.harmonics[0].coefficients[0] - mean, color: 4 });
  plot(box, {
    name: 'export-sample-curves', title: 'Sample: coefficients C_j against b/v, contact 1, with their band (test figure)',
    xLabel: 'b/v (s)', yLabel: 'C_j (N)', x: bv, markerX,
    curves: [...curves, { label: 'largest', y: hi, band: 'hi', marker: null }, { label: 'smallest', y: lo, band: 'lo', marker: null }],
    shade: [curves.length - 1],
  });
  // The stems: each harmonic's coefficient at its frequency (the spectrum).
  const fs = r0.harmonics.map((hm) => hm.frequency_hz);
  plot(box, {
    name: 'export-sample-stems', title: 'Sample: |C_j| against frequency, contact 1 (test figure)',
    xLabel: 'f (Hz)', yLabel: '|C_j| (N)', x: fs, stems: true,
    curves: [{ label: `${runs[0].name} |C_j|`, y: r0.harmonics.map((hm) => Math.abs(hm.coefficients[0])) }],
    vlines: [{ x: (fs[0] + fs.at(-1)) / 2, label: 'mark f' }],
  });
  // A band whose lower edge is below zero everywhere (a static load less
  // a larger peak bound): on log y uPlot has no lower line, and fills none.
  const top = Math.max(...hi);
  plot(box, {
    name: 'export-sample-band-below', title: 'Sample: a band whose lower edge is below zero (test figure)',
    xLabel: 'b/v (s)', yLabel: 'C_j (N)', x: bv, markerX: null,
    curves: [{ label: `${runs[0].name} h1 "C"`, y: c0[0], marker: null },
      { label: 'upper', y: bv.map(() => 2 * top), band: 'hi', marker: null }, { label: 'lower', y: bv.map(() => -top), band: 'lo', marker: null }],
  });
  // The time history when the scenario has one (thousands of points).
  const sims = runs.filter((r) => r.sim?.time && r.sim?.contact_forces);
  if (sims.length) {
    plot(box, {
      name: 'export-sample-history', title: 'Sample: dynamic tyre load at contact 1 against time (test figure)',
      xLabel: 't (s)', yLabel: 'F (N)', x: sims[0].sim.time, markerX: null,
      curves: sims.filter((r) => r.sim.time.length === sims[0].sim.time.length)
        .map((r, k) => ({ label: `${r.name} F_1`, y: r.sim.contact_forces[0], dash: DASH[k], marker: null })),
      shade: [0],
    });
  }
  return 3 + (sims.length ? 1 : 0);
});
const removeSamples = (page) => page.evaluate(() => {
  const P = window.potholed;
  for (const [k, e] of Object.entries(P.plotted)) {
    if (!k.startsWith('export-sample-')) continue;
    e.u.destroy();
    delete P.plotted[k];
  }
  document.querySelectorAll('.export-samples').forEach((b) => b.remove());
});

// How many of nine points across plot name, at height value, uPlot's
// canvas shows in the band's tint (its blue over white: blue well above
// red; the grid and the white are grey).
const bandTint = (page, name, value) => page.evaluate(([n, v]) => {
  const { u } = window.potholed.plotted[n];
  const { left, width } = u.bbox;
  let k = 0;
  for (let i = 1; i <= 9; i++) {
    const x = Math.round(left + (i / 10) * width);
    const y = Math.round(u.valToPos(v, 'y', true));
    const [red, , blue] = u.ctx.getImageData(x, y, 1, 1).data;
    if (blue - red > 8) k++;
  }
  return k;
}, [name, value]);

// The names of the plots whose chart is drawn.
const drawnPlots = (page) => page.evaluate(() => Object.entries(window.potholed.plotted)
  .filter(([, e]) => e.u && e.u.ctx.canvas.width > 0 && e.root.isConnected).map(([k]) => k));

// What the test compares an export with, from the page: the data, the
// labels, the positions uPlot gives each value (CSS px of the plotting
// box), the marker and the figure's size.
const plotFacts = (page, name) => page.evaluate((n) => {
  const e = window.potholed.plotted[n];
  const { u, spec } = e;
  const series = u.series.map((s, i) => {
    if (i === 0) return null;
    const pts = [];
    u.data[i].forEach((v, j) => {
      if (v === null || v === undefined) return;
      const x = u.valToPos(u.data[0][j], 'x', false);
      const y = u.valToPos(v, s.scale ?? 'y', false);
      if (Number.isFinite(x) && Number.isFinite(y)) pts.push([j, x, y]);
    });
    return { label: s.label, show: s.show !== false, pts, spanGaps: s.spanGaps === true };
  });
  // What a person sees of the figure: its caption down to uPlot's legend
  // (the figure itself may be wider than its chart).
  const cap = e.root.querySelector('figcaption').getBoundingClientRect();
  const chart = u.root.getBoundingClientRect();
  const fig = { width: chart.width, height: chart.bottom - cap.top };
  return {
    title: spec.title, xLabel: spec.xLabel, yLabel: spec.yLabel, stems: !!spec.stems,
    data: u.data, labels: u.series.map((s) => s.label), series, markerIndex: e.markerIndex,
    logX: u.scales.x.distr === 3, logY: u.scales.y.distr === 3,
    xTicks: (u.axes[0]._values ?? []).filter((v) => v !== null && v !== undefined).map(String),
    yTicks: (u.axes[1]._values ?? []).filter((v) => v !== null && v !== undefined).map(String),
    shaded: (e.shaded ?? []).length,
    shadeX: (e.shaded ?? []).map(([a, b]) => [u.valToPos(a, 'x', false), u.valToPos(b, 'x', false)]),
    // The bands uPlot fills: both edges shown and with a value to draw
    // (log y drops the values at or below zero, so a lower edge below zero
    // leaves no band), and where each edge's line is.
    bands: (u.bands ?? []).map((b) => b.series.map((si) => series[si]))
      .filter(([a, b]) => a && b && a.show && b.show && a.pts.length && b.pts.length)
      .map(([a, b]) => ({ hi: a.label, lo: b.label, top: a.pts.map(([, x, y]) => [x, y]), bottom: b.pts.map(([, x, y]) => [x, y]) })),
    bandsSet: (u.bands ?? []).length,
    vlines: (spec.vlines ?? []).filter((m) => { const x = u.valToPos(m.x, 'x', false); return x >= 0 && x <= u.bbox.width / (u.ctx.canvas.width / u.width); }).length,
    figW: fig.width, figH: fig.height, boxH: u.bbox.height / (u.ctx.canvas.width / u.width), dpr: devicePixelRatio, panel: e.root.closest('[data-panel]')?.dataset.panel ?? null,
  };
}, name);

// Chromium drops an <a download> click without a word when the page has
// started about ten downloads within the last second or so (its guard
// against pages that flood a person with files; the download event never
// comes).  A person does not click that fast, the test does: it leaves
// DOWNLOAD_GAP ms between its clicks, which measured clear of the guard.
const DOWNLOAD_GAP = 150;
let lastDownload = 0;

// Clicks the export button kind of plot name; the download's name and text.
async function exported(page, name, kind) {
  await showPlot(page, name);
  const wait = lastDownload + DOWNLOAD_GAP - Date.now();
  if (wait > 0) await page.waitForTimeout(wait);
  lastDownload = Date.now();
  const has = await page.evaluate(([n, k]) => !!window.potholed.plotted[n].root.querySelector(`button[data-export="${k}"]`), [name, kind]);
  check(has, `plot ${name} has no ${kind} button`);
  const button = page.locator(`figure.plot[data-plot="${name}"] button[data-export="${kind}"]`);
  const [dl] = await Promise.all([page.waitForEvent('download'), button.click()]);
  const buf = readFileSync(await dl.path());
  return { file: dl.suggestedFilename(), buf, text: buf.toString('utf8') };
}

// What the SVG holds, read by the browser's XML parser.
const readSvg = (page, text) => page.evaluate((t) => {
  const doc = new DOMParser().parseFromString(t, 'image/svg+xml');
  const err = doc.getElementsByTagName('parsererror');
  if (err.length) return { error: err[0].textContent };
  const root = doc.documentElement;
  const num = (s) => Number(s);
  const pairs = (d) => [...d.matchAll(/([ML])\s*(-?[\d.]+(?:e[+-]?\d+)?)[ ,]\s*(-?[\d.]+(?:e[+-]?\d+)?)/gi)].map((m) => [m[1], num(m[2]), num(m[3])]);
  const bySeries = {};
  for (const p of root.querySelectorAll('path[data-series]')) {
    const k = p.getAttribute('data-series');
    (bySeries[k] ??= { runs: [], stems: [] });
    const ps = pairs(p.getAttribute('d'));
    if (p.getAttribute('class') === 'stems') {
      for (let i = 0; i + 1 < ps.length; i += 2) bySeries[k].stems.push([ps[i], ps[i + 1]]);
    } else bySeries[k].runs.push(ps);
  }
  const circles = [...root.querySelectorAll('circle[data-series]')].map((c) => ({
    series: c.getAttribute('data-series'), index: num(c.getAttribute('data-index')), cx: num(c.getAttribute('cx')), cy: num(c.getAttribute('cy')),
  }));
  const texts = [...root.querySelectorAll('text')].map((x) => [...x.childNodes].map((c) => c.textContent).join(' ').replace(/\s+/g, ' ').trim());
  const axisTicks = (a) => [...root.querySelectorAll(`g.axis[data-axis="${a}"] text.tick-label`)].map((x) => x.textContent);
  return {
    name: root.localName, ns: root.namespaceURI, width: num(root.getAttribute('width')), height: num(root.getAttribute('height')),
    title: root.querySelector('title')?.textContent, texts, bySeries, circles,
    xTicks: axisTicks('x'), yTicks: axisTicks('y'), clip: !!root.querySelector('clipPath'),
    shades: root.querySelectorAll('rect.shade').length,
    shadeX: [...root.querySelectorAll('rect.shade')].map((r) => [num(r.getAttribute('x')), num(r.getAttribute('width'))]),
    // Each band: its path and the path of the clip it is drawn through.
    bands: [...root.querySelectorAll('path.band')].map((b) => {
      const ref = /url\(#([^)]+)\)/.exec(b.getAttribute('clip-path') ?? '')?.[1];
      const clip = ref ? [...root.querySelectorAll('clipPath')].find((c) => c.getAttribute('id') === ref)?.querySelector('path') : null;
      return { hi: b.getAttribute('data-band-hi'), lo: b.getAttribute('data-band-lo'), d: pairs(b.getAttribute('d')), clip: clip ? pairs(clip.getAttribute('d')) : null };
    }),
    vlines: root.querySelectorAll('line.vline').length,
  };
}, text);

// The SVG of plot name against the page's numbers: every point drawn at
// uPlot's position of its value within 0.5 px.  Returns the count checked.
function checkSvg(svg, f, name) {
  check(!svg.error, `${name}: the SVG does not parse: ${svg.error}`);
  check(svg.name === 'svg' && svg.ns === 'http://www.w3.org/2000/svg', `${name}: the root is ${svg.ns} ${svg.name}`);
  const norm = (s) => String(s).replace(/\s+/g, ' ').trim();
  check(svg.title === f.title, `${name}: the SVG's title is ${svg.title}`);
  check(svg.texts.includes(norm(f.title)), `${name}: the title is not drawn (texts: ${svg.texts.slice(0, 5).join(' | ')})`);
  check(svg.texts.includes(f.xLabel) && svg.texts.includes(f.yLabel), `${name}: the axis labels ${f.xLabel}, ${f.yLabel} are not both drawn`);
  check(svg.clip, `${name}: no clipPath`);
  check(JSON.stringify(svg.xTicks) === JSON.stringify(f.xTicks) && JSON.stringify(svg.yTicks) === JSON.stringify(f.yTicks),
    `${name}: tick labels x ${svg.xTicks.join(' ')} / y ${svg.yTicks.join(' ')}, uPlot's x ${f.xTicks.join(' ')} / y ${f.yTicks.join(' ')}`);
  check(svg.shades === f.shaded, `${name}: ${svg.shades} shaded stretches, the plot has ${f.shaded}`);
  f.shadeX.forEach(([a, b], k) => check(Math.abs(svg.shadeX[k][0] - Math.min(a, b)) <= 0.5 && svg.shadeX[k][1] >= Math.abs(b - a) - 0.5,
    `${name}: shaded stretch ${k + 1} at ${svg.shadeX[k].join(' + ')}, valToPos ${a} to ${b}`));
  if (name === 'export-sample-curves') check(f.shaded > 0 && f.bands.length > 0, `${name}: the sample has ${f.shaded} shaded stretches, ${f.bands.length} bands`);
  if (/-loads$/.test(name) && !f.logY) check(f.bands.length > 0, `${name}: the loads plot fills no band (static load plus or minus the peak bound)`);
  if (name === 'export-sample-stems') check(f.vlines > 0 && f.stems, `${name}: the sample has ${f.vlines} marks`);
  check(svg.vlines === f.vlines, `${name}: ${svg.vlines} vertical marks, the plot shows ${f.vlines}`);
  const close = (a, b) => Math.abs(a - b) <= 0.5;
  // The bands uPlot fills, each as it fills it: below the upper edge's
  // line down to the bottom of the box, through a clip above the lower
  // edge's line up to the top; both lines at valToPos.
  check(svg.bands.length === f.bands.length, `${name}: ${svg.bands.length} bands in the SVG, uPlot fills ${f.bands.length} (of ${f.bandsSet})`);
  f.bands.forEach((b, k) => {
    const g = svg.bands[k];
    check(g.hi === b.hi && g.lo === b.lo, `${name}: band ${k + 1} is between ${g.hi} and ${g.lo}, uPlot's between ${b.hi} and ${b.lo}`);
    check(g.clip, `${name}: band ${k + 1} has no clip path`);
    const edge = (got, want, what) => {
      check(got.length === want.length + 2, `${name}: band ${k + 1}'s ${what} has ${got.length - 2} points, the edge ${want.length}`);
      want.forEach(([x, y], i) => check(close(got[i][1], x) && close(got[i][2], y), `${name}: band ${k + 1}'s ${what} point ${i} at ${got[i][1]}, ${got[i][2]}; valToPos ${x}, ${y}`));
    };
    edge(g.d, b.top, 'upper edge');
    edge(g.clip, b.bottom, 'lower edge');
    check(close(g.d.at(-1)[2], f.boxH) && close(g.clip.at(-1)[2], 0), `${name}: band ${k + 1} is not closed at the bottom (${g.d.at(-1)[2]}) and its clip at the top (${g.clip.at(-1)[2]}) of the box`);
  });
  let n = 0;
  f.series.forEach((s, si) => {
    if (!s || !s.show) return;
    const got = svg.bySeries[s.label];
    // A series with no value to draw (all at or below zero on log y):
    // uPlot draws no line, nor does the SVG.
    if (!s.pts.length) {
      check(!got, `${name}: a path for series ${s.label}, which has no value to draw`);
      return;
    }
    check(got, `${name}: no path for series ${s.label}`);
    if (f.stems) {
      check(got.stems.length === s.pts.length, `${name} ${s.label}: ${got.stems.length} stems, ${s.pts.length} values`);
      s.pts.forEach(([j, x, y], k) => {
        const [[, x0], [, x1, y1]] = got.stems[k];
        check(close(x0, x) && close(x1, x) && close(y1, y), `${name} ${s.label} stem ${k} (index ${j}): top at ${x1}, ${y1}; valToPos ${x}, ${y}`);
        n++;
      });
    } else {
      const drawn = got.runs.flat();
      check(drawn.length === s.pts.length, `${name} ${s.label}: ${drawn.length} points in ${got.runs.length} paths, ${s.pts.length} values that are not null`);
      if (s.spanGaps) check(got.runs.length === 1, `${name} ${s.label}: spans its gaps but has ${got.runs.length} paths`);
      got.runs.forEach((r) => check(r[0][0] === 'M' && r.slice(1).every((p) => p[0] === 'L'), `${name} ${s.label}: a run is not one M then L`));
      s.pts.forEach(([j, x, y], k) => {
        check(close(drawn[k][1], x) && close(drawn[k][2], y), `${name} ${s.label} point ${k} (index ${j}): at ${drawn[k][1]}, ${drawn[k][2]}; valToPos ${x}, ${y}`);
        n++;
      });
    }
    // The points uPlot shows: the marker of a curve, each stem's head.
    const dots = svg.circles.filter((c) => c.series === s.label);
    const want = f.stems ? s.pts : s.pts.filter(([j]) => j === f.markerIndex);
    check(dots.length === want.length, `${name} ${s.label}: ${dots.length} points drawn, uPlot shows ${want.length}`);
    want.forEach(([j, x, y]) => {
      const c = dots.find((d) => d.index === j);
      check(c && close(c.cx, x) && close(c.cy, y), `${name} ${s.label}: the point at index ${j} is at ${c?.cx}, ${c?.cy}; valToPos ${x}, ${y}`);
    });
  });
  return n;
}

// The CSV of plot name: the series labels, then String() of every value.
function checkPlotCsv(text, f, name) {
  const recs = parseCsv(text);
  check(JSON.stringify(recs[0]) === JSON.stringify(f.labels.map(String)), `${name}: CSV header ${JSON.stringify(recs[0])}, the series are ${JSON.stringify(f.labels)}`);
  check(recs.length === f.data[0].length + 1, `${name}: ${recs.length - 1} CSV rows, ${f.data[0].length} points`);
  for (let i = 0; i < f.data[0].length; i++) {
    for (let s = 0; s < f.data.length; s++) {
      const v = f.data[s][i];
      const want = v === null || v === undefined ? '' : String(v);
      check(recs[i + 1][s] === want, `${name}: CSV row ${i + 1} column ${s + 1} is ${recs[i + 1][s]}, the plot holds ${want}`);
    }
  }
  return f.data[0].length * f.data.length;
}

// Shows the panel of plot name (a hidden panel's plots are drawn again
// at their width when it is shown, so the facts are read after this).
async function showPlot(page, name) {
  const panel = await page.evaluate((n) => {
    const e = window.potholed.plotted[n];
    for (let d = e.root.closest('details'); d; d = d.parentElement?.closest('details')) d.open = true;
    return e.root.closest('[data-panel]')?.dataset.panel ?? null;
  }, name);
  if (panel && await page.locator(`[data-panel="${panel}"]`).isHidden()) await page.locator(`[data-tab="${panel}"]`).click();
}

// Every export of plot name, checked; a one-line summary.
async function checkPlot(page, name) {
  await showPlot(page, name);
  const f = await plotFacts(page, name);
  const fileBase = `potholed-${f.title.toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/^-|-$/g, '').slice(0, 80).replace(/-$/, '')}`;
  const png = await exported(page, name, 'png');
  check(png.file === `${fileBase}.png`, `${name}: the PNG is called ${png.file}, not ${fileBase}.png`);
  const p = checkPng(png.buf, `${name} PNG`);
  const wantW = f.figW * f.dpr;
  const wantH = f.figH * f.dpr;
  check(p.width > 0.85 * wantW && p.width < 1.15 * wantW, `${name}: PNG ${p.width} px wide, the figure is ${f.figW} CSS px at ratio ${f.dpr}`);
  check(p.height > 0.6 * wantH && p.height < 1.4 * wantH, `${name}: PNG ${p.height} px high, the figure is ${f.figH} CSS px at ratio ${f.dpr}`);
  check(p.distinctRows > 10 && p.ink > 0.002 * p.pixels, `${name}: the PNG looks blank (${p.distinctRows} distinct rows, ${p.ink} dark pixels)`);
  const svgFile = await exported(page, name, 'svg');
  check(svgFile.file === `${fileBase}.svg`, `${name}: the SVG is called ${svgFile.file}`);
  const svg = await readSvg(page, svgFile.text);
  const pts = checkSvg(svg, f, name);
  const csv = await exported(page, name, 'csv');
  check(csv.file === `${fileBase}.csv`, `${name}: the CSV is called ${csv.file}`);
  const cells = checkPlotCsv(csv.text, f, name);
  return { pts, cells, png: `${p.width}x${p.height}`, f, svgText: svgFile.text };
}

// The plots of the page (all, or those pick names, each of which must be
// drawn), and the sample figures when withSamples, each exported and checked.
async function checkAllPlots(page, what, { pick = null, withSamples = true } = {}) {
  await showPanels(page);
  const samples = withSamples ? await addSamples(page) : 0;
  const drawn = await drawnPlots(page);
  check(drawn.length > 0, `${what}: no plot is drawn`);
  if (pick) pick.forEach((n) => check(drawn.includes(n), `${what}: no plot ${n} is drawn (drawn: ${drawn.join(' ')})`));
  const names = pick ?? drawn;
  let pts = 0;
  let cells = 0;
  const sizes = [];
  let bands = 0;
  let shades = 0;
  let marks = 0;
  for (const n of names) {
    const r = await checkPlot(page, n);
    sizes.push(r.png);
    pts += r.pts;
    cells += r.cells;
    bands += r.f.bands.length;
    shades += r.f.shaded;
    marks += r.f.vlines;
  }
  if (withSamples) await removeSamples(page);
  return `${what}: ${names.length} plots (${samples} samples), ${bands} bands, ${shades} shaded stretches, ${marks} marks, ${pts} SVG points at valToPos, ${cells} CSV cells, PNGs ${[...new Set(sizes)].join(' ')}`;
}

// ---- tables -----------------------------------------------------------------

// A test table with what CSV must quote and spans it must fill.
const addTestTable = (page) => page.evaluate(() => {
  const t = document.createElement('table');
  t.className = 'data export-test-table';
  const cap = t.createCaption();
  cap.textContent = 'Caption, not a row';
  const head = t.createTHead();
  const r0 = head.insertRow();
  const a = document.createElement('th');
  a.textContent = 'Mode';
  a.rowSpan = 2;
  const b = document.createElement('th');
  b.textContent = 'Contact 1';
  b.colSpan = 2;
  r0.append(a, b);
  const r1 = head.insertRow();
  for (const s of ['alpha "a" (N)', 'C, the coefficient (N)']) {
    const th = document.createElement('th');
    th.textContent = s;
    r1.append(th);
  }
  const body = t.createTBody();
  const rows = [['1', ' 1234.5 ', 'line one\nline two'], ['2', '-0.25']];
  for (const r of rows) {
    const tr = body.insertRow();
    for (const c of r) tr.insertCell().textContent = c;
  }
  const box = document.createElement('div');
  box.className = 'export-test';
  box.append(window.potholed.exportApi.tableButton(t), t);
  document.body.append(box);
  return [['Mode', 'Contact 1', 'Contact 1'], ['Mode', 'alpha "a" (N)', 'C, the coefficient (N)'],
    ['1', '1234.5', 'line one\nline two'], ['2', '-0.25', '']];
});

// Every table on the page: its CSV (tableCsv, what its button saves) and
// its cells.  Tables without spans are read here cell by cell.
const tablesOnPage = (page) => page.evaluate(() => [...document.querySelectorAll('table')].map((t, k) => {
  const spans = [...t.querySelectorAll('th, td')].some((c) => c.colSpan > 1 || c.rowSpan > 1);
  return {
    k, name: t.dataset.table ?? t.className, spans,
    csv: window.potholed.exportApi.tableCsv(t),
    cells: [...t.rows].map((r) => [...r.cells].map((c) => c.textContent.trim())),
    test: t.classList.contains('export-test-table'),
  };
}));

export const CASES = {
  // As PNG, SVG and CSV: every plot of a quarter car (the loads with their
  // band and lift-off shading, the spectrum's stems, Phi_j and the
  // coefficient curves) and the sample figures (stems with marks, a band
  // through zero, a long history); then what two vehicles add (steel
  // against air: two bands, two vehicles' stems and curves) and what a
  // second contact adds (a half car's contact 2).
  async export_plots(browser) {
    const { ctx, page, w } = await open(browser);
    check(await load(page).then((r) => r.st) === 'done', await page.textContent('#status'));
    const out = [await checkAllPlots(page, 'quarter car')];
    let g = await generation(page);
    await page.click('#compare-steel-air');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    out.push(await checkAllPlots(page, 'steel against air', { pick: ['c1-loads', 'c1-spectrum', 'c1-coef-bv'], withSamples: false }));
    g = await generation(page);
    await page.selectOption('[data-test="preset-A"]', 'half-car');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    out.push(await checkAllPlots(page, 'half car', { pick: ['c2-loads', 'c2-spectrum', 'c2-coef-speed'], withSamples: false }));
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return out.join('; ');
  },

  // Every table's CSV re-reads to the table's cells, every record as
  // wide as the header.
  async export_tables(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await showPanels(page);
    const want = await addTestTable(page);
    const tables = await tablesOnPage(page);
    let cells = 0;
    for (const t of tables) {
      const recs = parseCsv(t.csv);
      const width = recs[0]?.length ?? 0;
      check(recs.every((r) => r.length === width), `table ${t.name}: records of ${[...new Set(recs.map((r) => r.length))].join(', ')} fields`);
      if (t.test) {
        check(JSON.stringify(recs) === JSON.stringify(want), `the test table's CSV reads ${JSON.stringify(recs)}, its cells are ${JSON.stringify(want)}`);
      } else if (!t.spans) {
        const padded = t.cells.map((r) => [...r, ...Array(Math.max(0, width - r.length)).fill('')]);
        check(JSON.stringify(recs) === JSON.stringify(padded), `table ${t.name}: the CSV reads ${JSON.stringify(recs).slice(0, 300)}, the table holds ${JSON.stringify(padded).slice(0, 300)}`);
      }
      cells += recs.length * width;
    }
    // The test table's button saves its CSV, named after its caption.
    const [tdl] = await Promise.all([page.waitForEvent('download'), page.locator('.export-test button[data-export="csv"]').click()]);
    const ttext = readFileSync(await tdl.path(), 'utf8');
    check(tdl.suggestedFilename() === 'potholed-caption-not-a-row.csv', `the test table's CSV is called ${tdl.suggestedFilename()}`);
    check(ttext === tables.find((t) => t.test).csv && JSON.stringify(parseCsv(ttext)) === JSON.stringify(want), `the test table's button saved ${JSON.stringify(ttext)}`);
    // The buttons beside the page's tables: each saves a CSV whose
    // records have one width.
    const buttons = page.locator('button[data-export="csv"]:not(figure.plot button):not(.export-test button)');
    const nb = await buttons.count();
    for (let i = 0; i < nb; i++) {
      const b = buttons.nth(i);
      const panel = await b.evaluate((el) => el.closest('[data-panel]')?.dataset.panel ?? null);
      if (panel) await page.locator(`[data-tab="${panel}"]`).click();
      if (!(await b.isVisible())) continue;
      const [dl] = await Promise.all([page.waitForEvent('download'), b.click()]);
      const recs = parseCsv(readFileSync(await dl.path(), 'utf8'));
      check(recs.length > 0 && recs.every((r) => r.length === recs[0].length), `${dl.suggestedFilename()}: records of different widths`);
      check(/^potholed-.*\.csv$/.test(dl.suggestedFilename()) || /\.csv$/.test(dl.suggestedFilename()), `a table CSV is called ${dl.suggestedFilename()}`);
    }
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `${tables.length} tables (${tables.length - 1} of the page, 1 with spans and quotes) re-read to their ${cells} cells; ${nb} table buttons`;
  },

  // Log axes: the loads and a curve plot on log y and log x, the spectrum's stems on
  // log y: every point of the SVG still at valToPos.
  async export_log_axes(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    await showPanels(page);
    await addSamples(page);
    const names = await drawnPlots(page);
    const out = [];
    // The loads (a band whose lower edge, static less peak bound, may be
    // below zero, and the lift-off shading), a sample's curves with a band
    // through zero on both log axes, the spectrum's stems.
    for (const want of [{ name: 'c1-loads', axes: ['log y', 'log x'] }, { name: 'export-sample-curves', axes: ['log y', 'log x'] },
      { name: 'c1-spectrum', axes: ['log y'] }, { name: 'export-sample-band-below', axes: ['log y'] }]) {
      const { name } = want;
      check(names.includes(name), `no plot ${name} is drawn (drawn: ${names.join(' ')})`);
      // The band below zero is filled on linear y, halfway up its upper
      // edge (at a few of the points a curve may cross).
      const top = await page.evaluate((n) => window.potholed.plotted[n].spec.curves.find((c) => c.band === 'hi')?.y[0] ?? null, name);
      if (name === 'export-sample-band-below') {
        check((await plotFacts(page, name)).bands.length === 1, `${name}: on linear y the band is not counted filled`);
        const t = await bandTint(page, name, top / 2);
        check(t >= 6, `${name}: on linear y only ${t} of 9 points halfway up the band are in its tint`);
      }
      await showPlot(page, name);
      for (const axis of want.axes) {
        const box = page.locator(`figure.plot[data-plot="${name}"]`).getByLabel(axis, { exact: true });
        await box.check();
      }
      const f = await plotFacts(page, name);
      check(f.logY && (want.axes.includes('log x') ? f.logX : true), `${name}: the scales are not log after the switch`);
      // Something is drawn: a time history from t = 0 on log x once left
      // uPlot without an x range, and the chart empty.
      check(f.series.some((x) => x && x.pts.length > 1), `${name}: no curve is drawn on ${want.axes.join(' and ')}`);
      const svg = await readSvg(page, (await exported(page, name, 'svg')).text);
      const n = checkSvg(svg, f, name);
      // What uPlot draws of a band whose lower edge has no value on log
      // y, on its canvas: nothing (nor does the SVG, checked above).
      if (name === 'export-sample-band-below') {
        const t = await bandTint(page, name, top / 10);
        check(f.bandsSet === 1 && f.bands.length === 0 && svg.bands.length === 0, `${name}: on log y ${f.bands.length} bands are counted filled, ${svg.bands.length} drawn in the SVG`);
        check(t <= 1, `${name}: on log y ${t} of 9 points below the upper edge are in the band's tint, yet its lower edge has no value there`);
      }
      // On a log axis equal ratios are equal distances: two points of a
      // series against their values (the positions are uPlot's, checked).
      const s = f.series.find((x) => x && x.pts.length >= 2);
      const [[j0, , y0], [j1, , y1]] = [s.pts[0], s.pts.at(-1)];
      const v0 = f.data[f.series.indexOf(s)][j0];
      const v1 = f.data[f.series.indexOf(s)][j1];
      if (v0 !== v1) check(Math.abs(y0 - y1) > 1, `${name}: two different values at the same height on log y`);
      out.push(`${name} on ${want.axes.join(' and ')}: ${n} points at valToPos, ${f.bands.length} of ${f.bandsSet} bands filled, ${f.shaded} shaded, y ticks ${f.yTicks.join(' ')}`);
    }
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return out.join('; ');
  },

  // At a device pixel ratio of 2 and 400 px wide: the PNG twice the
  // figure's CSS size,
  // the SVG still in CSS pixels at valToPos.  A context of its own (the
  // shared one is at ratio 1), watched like open()'s pages.
  async export_hidpi(browser) {
    const context = await browser.newContext({ viewport: { width: 400, height: 900 }, deviceScaleFactor: 2, acceptDownloads: true });
    const errors = [];
    try {
      const page = await context.newPage();
      page.on('console', (m) => m.type() === 'error' && errors.push(`console: ${m.text()}`));
      page.on('pageerror', (e) => errors.push(`exception: ${e.message}`));
      page.on('requestfailed', (r) => errors.push(`failed request: ${r.url()}`));
      check((await load(page)).st === 'done', await page.textContent('#status'));
      check(await page.evaluate(() => devicePixelRatio) === 2, 'the page is not at ratio 2');
      const out = await checkAllPlots(page, 'quarter car at ratio 2, 400 px wide');
      // A look at the narrow export: the title and the legend wrapped.
      await showPanels(page);
      await addSamples(page);
      const png = await exported(page, 'export-sample-curves', 'png');
      writeFileSync(join(opt.out, 'export-png-narrow.png'), png.buf);
      await page.locator('figure.plot[data-plot="export-sample-curves"]').screenshot({ path: join(opt.out, 'export-figure-narrow.png') });
      check(errors.length === 0, errors.join('; '));
      return out;
    } finally {
      await context.close();
    }
  },

  // One exported SVG shown as an image beside the figure on the page.
  async export_svg_sample(browser) {
    const { ctx, page, w } = await open(browser);
    await load(page);
    let g = await generation(page);
    await page.click('#compare-steel-air');
    check(await settled(page, g) === 'done', await page.textContent('#status'));
    await showPanels(page);
    await addSamples(page);
    const shots = [];
    for (const [name, log, tag] of [['export-sample-curves', false, ''], ['export-sample-stems', false, 'stems'], ['export-sample-curves', true, 'log'], ['export-sample-history', false, 'history'], ['c1-loads', false, 'loads']]) {
      if (!(await page.evaluate((n) => !!window.potholed.plotted[n], name))) continue;
      if (log) await page.locator(`figure.plot[data-plot="${name}"]`).getByLabel('log y', { exact: true }).check();
      const svg = (await exported(page, name, 'svg')).text;
      writeFileSync(join(opt.out, `export-png${tag && `-${tag}`}.png`), (await exported(page, name, 'png')).buf);
      const fig = page.locator(`figure.plot[data-plot="${name}"]`);
      await page.mouse.move(0, 0);
      await fig.screenshot({ path: join(opt.out, `export-figure${tag && `-${tag}`}.png`) });
      // A blank page of its own (no CSP there) with the SVG as an image.
      const blank = await page.context().newPage();
      await blank.setContent('<html><body style="margin:0;background:#eee"></body></html>');
      const size = await blank.evaluate(async (t) => {
        const img = document.createElement('img');
        img.src = `data:image/svg+xml;base64,${btoa(unescape(encodeURIComponent(t)))}`;
        document.body.append(img);
        await img.decode();
        return { w: img.naturalWidth, h: img.naturalHeight };
      }, svg);
      check(size.w > 100 && size.h > 100, `${name}: the SVG shows as ${size.w} x ${size.h}`);
      await blank.locator('img').screenshot({ path: join(opt.out, `export-svg${tag && `-${tag}`}.png`) });
      await blank.close();
      shots.push(`${tag || 'curves'} ${size.w}x${size.h}`);
    }
    g = await generation(page);
    check(w.errors.length === 0, w.errors.join('; '));
    await ctx.close();
    return `SVG images ${shots.join(', ')}; screenshots ${opt.out}/export-svg*.png beside export-figure*.png, export-png*.png`;
  },
};
