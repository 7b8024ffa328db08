// export: downloads of what the page shows: each plot as PNG, SVG or CSV
// (exportPlot), each table as CSV (tableCsv), and a CSV the API writes
// (csvButton with a fetcher).
//
// The PNG is the figure as a person sees it: the title, uPlot's canvas
// (plot and axes) and the legend, which uPlot keeps in HTML and is drawn
// here.  The SVG redraws the figure as vectors from the plotted data and
// uPlot's own scales and ticks (valToPos), so a reader can take the
// coordinates of every point from the file.

import { h } from './dom.js';
// plots.js imports this module too; plot is only used by the readers of
// window.potholed.exportApi (the browser tests' sample figures), long
// after both modules are evaluated.
import { plot, markLabelLeft } from './plots.js';

const SVGNS = 'http://www.w3.org/2000/svg';
const FONT = 'sans-serif';
const TITLE_SIZE = 14;
const LEGEND_SIZE = 12;
const NOTE_SIZE = 11;
// The series are clipped this far outside the plotting box, so a line on
// its edge (a stem at the highest frequency) is drawn whole, as uPlot does.
const CLIP_PAD = 2;

// Saves data (a Blob or a string) as a file called name.
export function download(name, data, type = 'text/plain') {
  const blob = data instanceof Blob ? data : new Blob([data], { type });
  const url = URL.createObjectURL(blob);
  const a = h('a', { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

// A file name from a title: lower case, words joined by '-'.
export function fileName(title, ext) {
  const base = String(title ?? '').toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/^-|-$/g, '').slice(0, 80)
    .replace(/-$/, '');
  return `potholed-${base || 'export'}.${ext}`;
}

// One CSV field, quoted only when RFC 4180 needs it.
export function csvField(t) {
  const s = String(t);
  return /[",\r\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}
const csvRecord = (cells) => cells.map(csvField).join(',');

// The plot's data as CSV: x, then each series, one row a point; numbers
// as String(number) (the shortest text that reads back the same double).
export function plotCsv(entry) {
  const { u } = entry;
  const head = csvRecord(u.series.map((s, i) => s.label ?? (i === 0 ? 'x' : `series ${i}`)));
  const cell = (v) => (v === null || v === undefined ? '' : String(v));
  const rows = u.data[0].map((x, i) => u.data.map((col) => cell(col[i])).join(','));
  return `${[head, ...rows].join('\r\n')}\r\n`;
}

// ---- what the PNG and the SVG share ---------------------------------------

// The pixel ratio uPlot drew at (its canvas is width * ratio wide).
const ratioOf = (u) => (u.ctx.canvas.width / u.width) || devicePixelRatio || 1;

// A uPlot option that may be a function (u, index) or a value.
const val = (u, v, i) => (typeof v === 'function' ? v(u, i) : v);

let measurer = null;
function textWidth(text, font) {
  measurer ??= document.createElement('canvas').getContext('2d');
  measurer.font = font;
  return measurer.measureText(text).width;
}

// Lines of text no wider than width (in the font), broken at spaces.
function wrap(text, font, width) {
  const words = String(text).split(/\s+/).filter(Boolean);
  const lines = [];
  let line = '';
  for (const w of words) {
    const next = line ? `${line} ${w}` : w;
    if (line && textWidth(next, font) > width) {
      lines.push(line);
      line = w;
    } else line = next;
  }
  if (line) lines.push(line);
  return lines.length ? lines : [''];
}

// The series a person sees (uPlot's shown ones), with their look.
function seriesLook(u) {
  const out = [];
  u.series.forEach((s, i) => {
    if (i === 0 || s.show === false) return;
    out.push({
      i,
      label: String(s.label ?? `series ${i}`),
      stroke: s._stroke ?? val(u, s.stroke, i) ?? '#000',
      width: s.width ?? 1,
      dash: Array.isArray(s.dash) && s.dash.length ? s.dash : null,
    });
  });
  return out;
}

// Where the figure's parts go, in CSS pixels: the title lines on top,
// uPlot's chart below them, then the legend's items in rows.
function layout(entry) {
  const { u, spec } = entry;
  const W = u.width;
  const pad = 8;
  const titleFont = `bold ${TITLE_SIZE}px ${FONT}`;
  const legendFont = `${LEGEND_SIZE}px ${FONT}`;
  const title = wrap(spec.title ?? '', titleFont, W - 2 * pad);
  // The figure's note (what the curves are, in a few words) under the title.
  const noteFont = `${NOTE_SIZE}px ${FONT}`;
  const note = spec.note ? wrap(spec.note, noteFont, W - 2 * pad) : [];
  const noteTop = pad + title.length * (TITLE_SIZE + 4);
  const titleH = noteTop + note.length * (NOTE_SIZE + 4) + 4;
  const items = [];
  const swatch = 26;
  let x = pad;
  let row = 0;
  const rowH = LEGEND_SIZE + 8;
  for (const s of seriesLook(u)) {
    const w = swatch + 6 + textWidth(s.label, legendFont) + 16;
    if (x > pad && x + w > W - pad) {
      x = pad;
      row += 1;
    }
    items.push({ ...s, x, row });
    x += w;
  }
  const chartTop = titleH;
  const legendTop = chartTop + u.height + 4;
  const legendH = items.length ? (row + 1) * rowH + pad : 0;
  return {
    W, H: legendTop + legendH, pad, title, titleFont, note, noteFont, noteTop, legendFont, swatch, rowH,
    chartTop, legendTop, items,
  };
}

// ---- PNG ------------------------------------------------------------------

// The plot as PNG (a Blob): title, chart and legend on white, at the
// pixel ratio uPlot drew its canvas with.
export function plotPng(entry) {
  const { u } = entry;
  const r = ratioOf(u);
  const L = layout(entry);
  const can = document.createElement('canvas');
  can.width = Math.round(L.W * r);
  can.height = Math.round(L.H * r);
  const g = can.getContext('2d');
  g.scale(r, r);
  g.fillStyle = '#fff';
  g.fillRect(0, 0, L.W, L.H);
  g.fillStyle = '#000';
  g.font = L.titleFont;
  g.textBaseline = 'alphabetic';
  L.title.forEach((line, k) => g.fillText(line, L.pad, L.pad + TITLE_SIZE + k * (TITLE_SIZE + 4)));
  g.fillStyle = '#555';
  g.font = L.noteFont;
  L.note.forEach((line, k) => g.fillText(line, L.pad, L.noteTop + NOTE_SIZE + k * (NOTE_SIZE + 4)));
  g.drawImage(u.ctx.canvas, 0, L.chartTop, u.width, u.height);
  g.font = L.legendFont;
  g.textBaseline = 'middle';
  for (const it of L.items) {
    const y = L.legendTop + it.row * L.rowH + L.rowH / 2;
    g.save();
    g.strokeStyle = it.stroke;
    g.lineWidth = Math.max(it.width, 1.5);
    g.setLineDash(it.dash ?? []);
    g.beginPath();
    g.moveTo(it.x, y);
    g.lineTo(it.x + L.swatch, y);
    g.stroke();
    g.restore();
    g.fillStyle = '#000';
    g.fillText(it.label, it.x + L.swatch + 6, y);
  }
  return new Promise((resolve, reject) => can.toBlob((b) => (b ? resolve(b) : reject(new Error('the browser made no PNG'))), 'image/png'));
}

// ---- SVG ------------------------------------------------------------------

const esc = (t) => String(t).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;')
  .replace(/"/g, '&quot;').replace(/'/g, '&apos;');
// Coordinates to 1/100 px: far below what the eye or a test can tell.
const n2 = (v) => String(Math.round(v * 100) / 100);

// A CSS colour as SVG 1.1 paint: rgba() is not SVG 1.1, so its alpha
// becomes an opacity attribute.
function paint(color, what) {
  const m = /^rgba\(\s*([\d.]+)\s*,\s*([\d.]+)\s*,\s*([\d.]+)\s*,\s*([\d.]+)\s*\)$/.exec(String(color ?? ''));
  if (!m) return `${what}="${esc(color ?? 'none')}"`;
  return `${what}="rgb(${m[1]},${m[2]},${m[3]})" ${what}-opacity="${m[4]}"`;
}

const attrs = (o) => Object.entries(o).filter(([, v]) => v !== null && v !== undefined && v !== '')
  .map(([k, v]) => `${k}="${esc(v)}"`).join(' ');

// An element as text: name, attributes, and raw (already escaped) content.
function el(name, o, raw, extra = '') {
  const a = attrs(o);
  const open = `<${name}${a ? ` ${a}` : ''}${extra ? ` ${extra}` : ''}`;
  return raw === undefined ? `${open}/>` : `${open}>${raw}</${name}>`;
}

// The text's y for a canvas-style baseline (SVG 1.1 renderers differ on
// dominant-baseline, so the shift is written out).
function baseY(y, size, baseline) {
  if (baseline === 'top') return y + size * 0.8;
  if (baseline === 'middle') return y + size * 0.35;
  return y - size * 0.2; // 'bottom'
}

function fontSize(font, fallback) {
  const m = /(\d+(?:\.\d+)?)px/.exec(String(font ?? ''));
  return m ? Number(m[1]) : fallback;
}

// The index runs a curve is drawn in: broken at null (or off a log
// axis) unless the series spans its gaps, as uPlot does.
function runs(u, si, xpos, ypos) {
  const ys = u.data[si];
  const span = u.series[si].spanGaps === true;
  const out = [];
  let cur = [];
  for (let i = 0; i < ys.length; i++) {
    const ok = ys[i] !== null && ys[i] !== undefined && Number.isFinite(xpos[i]) && Number.isFinite(ypos[i]);
    if (ok) cur.push(i);
    else if (!span && cur.length) {
      out.push(cur);
      cur = [];
    }
  }
  if (cur.length) out.push(cur);
  return out;
}

// The indices whose points uPlot shows for series si (its own rule:
// points.show, then points.filter).
function pointIndices(u, si) {
  const s = u.series[si];
  const p = s.points ?? {};
  const [i0, i1] = u.series[0].idxs ?? [0, u.data[0].length - 1];
  const gaps = s._paths?.gaps ?? null;
  let show = false;
  try {
    show = typeof p.show === 'function' ? p.show(u, si, i0, i1, gaps) : !!p.show;
  } catch {
    show = false;
  }
  const idxs = typeof p.filter === 'function' ? p.filter(u, si, show, gaps) : null;
  if (Array.isArray(idxs)) return idxs;
  if (!show) return [];
  const all = [];
  for (let i = i0; i <= i1; i++) all.push(i);
  return all;
}

// The line of a band's edge, series si: its drawable points (CSS px of
// the plotting box), null when it has none (uPlot then fills no band).
// Only edges that span their gaps are drawn (those of plots.js do): an
// edge that does not is clipped at its gaps by uPlot, which this does not
// copy.
function bandEdge(u, si, xpos) {
  const s = u.series[si];
  if (!s || s.spanGaps !== true) return null;
  const pts = [];
  u.data[si].forEach((v, i) => {
    if (v === null || v === undefined) return;
    const y = u.valToPos(v, s.scale ?? 'y', false);
    if (Number.isFinite(xpos[i]) && Number.isFinite(y)) pts.push([xpos[i], y]);
  });
  return pts.length ? pts : null;
}

// The plot as a standalone SVG 1.1 document (a string).
export function plotSvg(entry) {
  const { u, spec } = entry;
  const L = layout(entry);
  const r = ratioOf(u);
  const box = { left: u.bbox.left / r, top: u.bbox.top / r, width: u.bbox.width / r, height: u.bbox.height / r };
  const id = `potholed-clip-${String(spec.name ?? 'plot').replace(/[^A-Za-z0-9_-]/g, '-')}`;
  const xs = u.data[0];
  const xpos = xs.map((x) => u.valToPos(x, 'x', false));
  const out = [];
  out.push('<?xml version="1.0" encoding="UTF-8"?>');
  out.push(`<svg xmlns="${SVGNS}" version="1.1" width="${n2(L.W)}" height="${n2(L.H)}" viewBox="0 0 ${n2(L.W)} ${n2(L.H)}" font-family="${FONT}">`);
  out.push(el('title', {}, esc(spec.title ?? '')));
  out.push(el('rect', { x: 0, y: 0, width: n2(L.W), height: n2(L.H), fill: '#fff' }));
  // The title.
  out.push(el('text', { class: 'title', x: L.pad, y: 0, 'font-size': TITLE_SIZE, 'font-weight': 'bold', fill: '#000' },
    L.title.map((line, k) => el('tspan', { x: L.pad, y: n2(L.pad + TITLE_SIZE + k * (TITLE_SIZE + 4)) }, esc(line))).join('')));

  if (L.note.length) {
    out.push(el('text', { class: 'note', x: L.pad, y: 0, 'font-size': NOTE_SIZE, fill: '#555' },
      L.note.map((line, k) => el('tspan', { x: L.pad, y: n2(L.noteTop + NOTE_SIZE + k * (NOTE_SIZE + 4)) }, esc(line))).join('')));
  }
  // The chart: uPlot's coordinates (CSS pixels of its root) below the
  // title; the plotting box inside it.
  out.push(`<g class="chart" transform="translate(0,${n2(L.chartTop)})">`);
  out.push(el('defs', {}, el('clipPath', { id }, el('rect', { x: -CLIP_PAD, y: -CLIP_PAD, width: n2(box.width + 2 * CLIP_PAD), height: n2(box.height + 2 * CLIP_PAD) }))));
  out.push(svgAxes(u, box));
  out.push(`<g class="plot" transform="translate(${n2(box.left)},${n2(box.top)})">`);
  out.push(el('rect', { class: 'box', x: 0, y: 0, width: n2(box.width), height: n2(box.height), fill: 'none', stroke: '#bbb', 'stroke-width': 1 }));
  out.push(`<g clip-path="url(#${id})">`);
  // The shaded stretches (lift-off), across the plot's height.
  for (const [x0, x1] of entry.shaded ?? []) {
    const a = u.valToPos(x0, 'x', false);
    const b = u.valToPos(x1, 'x', false);
    if (!Number.isFinite(a) || !Number.isFinite(b)) continue;
    out.push(el('rect', {
      class: 'shade', x: n2(Math.min(a, b)), y: 0, width: n2(Math.max(Math.abs(b - a), 2)), height: n2(box.height),
      fill: 'rgb(192,57,43)', 'fill-opacity': 0.18,
    }));
  }
  // The bands, as uPlot fills them (its default dir -1): the region below
  // the upper edge's line, down to the bottom of the plot, clipped to the
  // region above the lower edge's line, up to its top; each line from its
  // first value to its last, across its gaps.  uPlot fills nothing when
  // either edge has no value to draw (on a log axis, a lower edge that is
  // zero or negative everywhere: log y drops those values).
  u.bands?.forEach((band, bi) => {
    const [hi, lo] = band.series;
    const up = bandEdge(u, hi, xpos);
    const down = bandEdge(u, lo, xpos);
    if (!up || !down || !u.series[hi].show || !u.series[lo].show) return;
    const cid = `${id}-band-${bi + 1}`;
    const line = (pts) => pts.map(([x, y], k) => `${k ? 'L' : 'M'}${n2(x)},${n2(y)}`).join('');
    const ends = (pts, y) => `L${n2(pts.at(-1)[0])},${n2(y)}L${n2(pts[0][0])},${n2(y)}Z`;
    out.push(el('clipPath', { id: cid }, el('path', { d: `${line(down)}${ends(down, 0)}` })));
    out.push(el('path', {
      class: 'band', 'data-band-hi': u.series[hi].label, 'data-band-lo': u.series[lo].label,
      d: `${line(up)}${ends(up, box.height)}`, stroke: 'none', 'clip-path': `url(#${cid})`,
    }, undefined, paint(val(u, band.fill, bi) ?? 'rgba(0,0,0,0.1)', 'fill')));
  });
  // The vertical marks with their labels.
  for (const m of spec.vlines ?? []) {
    const x = u.valToPos(m.x, 'x', false);
    if (!Number.isFinite(x) || x < 0 || x > box.width) continue;
    out.push(el('line', {
      class: 'vline', x1: n2(x), y1: 0, x2: n2(x), y2: n2(box.height), stroke: '#7b1fa2', 'stroke-width': 1, 'stroke-dasharray': '4 3',
    }));
    // As on the canvas: left of the line where the label would run past
    // the right edge.
    const measure = document.createElement('canvas').getContext('2d');
    measure.font = '11px sans-serif';
    const left = markLabelLeft(x, measure.measureText(m.label ?? '').width, box.width);
    out.push(el('text', {
      class: 'vline-label', x: n2(left ? x - 3 : x + 3), y: 12, 'font-size': 11, fill: '#7b1fa2', 'text-anchor': left ? 'end' : 'start',
    }, esc(m.label ?? '')));
  }
  // The series: one path per unbroken run, or the stems.
  const dots = [];
  for (const s of seriesLook(u)) {
    const si = s.i;
    const scale = u.series[si].scale ?? 'y';
    const ypos = u.data[si].map((v) => (v === null || v === undefined ? NaN : u.valToPos(v, scale, false)));
    const look = { 'data-series': s.label, fill: 'none', 'stroke-width': s.width, 'stroke-dasharray': s.dash ? s.dash.join(' ') : null, 'stroke-linejoin': 'round' };
    if (spec.stems) {
      const ys = u.data[si];
      const sc = u.scales[scale];
      const base = u.valToPos(sc.distr === 3 ? sc.min : Math.max(sc.min, Math.min(0, sc.max)), scale, false);
      const d = [];
      for (let i = 0; i < ys.length; i++) {
        if (ys[i] === null || ys[i] === undefined || !Number.isFinite(xpos[i]) || !Number.isFinite(ypos[i])) continue;
        d.push(`M${n2(xpos[i])},${n2(base)}L${n2(xpos[i])},${n2(ypos[i])}`);
      }
      if (d.length) out.push(el('path', { class: 'stems', ...look, d: d.join('') }, undefined, paint(s.stroke, 'stroke')));
    } else {
      for (const run of runs(u, si, xpos, ypos)) {
        const d = run.map((i, k) => `${k ? 'L' : 'M'}${n2(xpos[i])},${n2(ypos[i])}`).join('');
        out.push(el('path', { class: 'series', ...look, d }, undefined, paint(s.stroke, 'stroke')));
      }
    }
    // The points uPlot shows (the marker of a curve, every stem's head),
    // drawn above every line and unclipped, as uPlot draws them.
    const p = u.series[si].points ?? {};
    const size = p.size ?? 5;
    const pfill = val(u, p._fill ?? p.fill, si) ?? '#fff';
    const pstroke = val(u, p._stroke ?? p.stroke, si) ?? s.stroke;
    for (const i of pointIndices(u, si)) {
      if (!Number.isFinite(xpos[i]) || !Number.isFinite(ypos[i])) continue;
      dots.push(el('circle', {
        class: 'point', 'data-series': s.label, 'data-index': i, cx: n2(xpos[i]), cy: n2(ypos[i]), r: n2(size / 2),
        'stroke-width': p.width ?? s.width,
      }, undefined, `${paint(pfill, 'fill')} ${paint(pstroke, 'stroke')}`));
    }
  }
  out.push('</g>');
  out.push(...dots);
  out.push('</g></g>');
  // The legend: each series' line (colour, width, dash) and label.
  out.push('<g class="legend">');
  for (const it of L.items) {
    const y = L.legendTop + it.row * L.rowH + L.rowH / 2;
    out.push(el('line', {
      x1: n2(it.x), y1: n2(y), x2: n2(it.x + L.swatch), y2: n2(y),
      'stroke-width': Math.max(it.width, 1.5), 'stroke-dasharray': it.dash ? it.dash.join(' ') : null,
    }, undefined, paint(it.stroke, 'stroke')));
    out.push(el('text', { x: n2(it.x + L.swatch + 6), y: n2(baseY(y, LEGEND_SIZE, 'middle')), 'font-size': LEGEND_SIZE, fill: '#000' }, esc(it.label)));
  }
  out.push('</g>');
  out.push('</svg>');
  return `${out.join('\n')}\n`;
}

// Both axes as uPlot drew them: grid lines, ticks, tick labels (its own
// splits and formatted values) and the axis label.
function svgAxes(u, box) {
  const out = ['<g class="axes">'];
  u.axes.forEach((axis, ai) => {
    if (axis.show === false || axis._show === false) return;
    const side = axis.side ?? (ai === 0 ? 2 : 3);
    const ori = side % 2; // 0: horizontal (x), 1: vertical (y)
    const dir = side === 0 || side === 3 ? -1 : 1;
    const scale = axis.scale ?? (ai === 0 ? 'x' : 'y');
    const color = val(u, axis.stroke, ai) ?? '#000';
    const pos = axis._pos ?? (ori === 0 ? box.top + box.height : box.left);
    const tick = axis.ticks?.show === false ? 0 : axis.ticks?.size ?? 10;
    const gap = axis.gap ?? 5;
    const size = fontSize(axis.font?.[0], 12);
    const splits = axis._splits ?? [];
    const values = axis._values ?? [];
    const gstroke = val(u, axis.grid?.stroke, ai) ?? 'rgba(0,0,0,0.07)';
    const tstroke = val(u, axis.ticks?.stroke, ai) ?? gstroke;
    const at = (v) => u.valToPos(v, scale, false) + (ori === 0 ? box.left : box.top);
    out.push(`<g class="axis" data-axis="${scale}">`);
    splits.forEach((v, k) => {
      const p = at(v);
      if (!Number.isFinite(p)) return;
      if (axis.grid?.show !== false) {
        const g = ori === 0
          ? { x1: n2(p), y1: n2(box.top), x2: n2(p), y2: n2(box.top + box.height) }
          : { x1: n2(box.left), y1: n2(p), x2: n2(box.left + box.width), y2: n2(p) };
        out.push(el('line', { class: 'grid', ...g, 'stroke-width': axis.grid?.width ?? 2 }, undefined, paint(gstroke, 'stroke')));
      }
      if (tick) {
        const t = ori === 0
          ? { x1: n2(p), y1: n2(pos), x2: n2(p), y2: n2(pos + dir * tick) }
          : { x1: n2(pos), y1: n2(p), x2: n2(pos + dir * tick), y2: n2(p) };
        out.push(el('line', { class: 'tick', ...t, 'stroke-width': axis.ticks?.width ?? 2 }, undefined, paint(tstroke, 'stroke')));
      }
      const text = values[k];
      if (text === null || text === undefined) return;
      const off = pos + dir * (tick + gap);
      const a = ori === 0
        ? { x: n2(p), y: n2(baseY(off, size, side === 2 ? 'top' : 'bottom')), 'text-anchor': 'middle' }
        : { x: n2(off), y: n2(baseY(p, size, 'middle')), 'text-anchor': side === 3 ? 'end' : 'start' };
      out.push(el('text', { class: 'tick-label', ...a, 'font-size': size, fill: color }, esc(text)));
    });
    if (axis.label !== null && axis.label !== undefined) {
      const lsize = fontSize(axis.labelFont?.[0], 12);
      const lpos = (axis._lpos ?? pos + dir * ((axis._size ?? 50))) + (axis.labelGap ?? 0) * dir;
      const label = typeof axis.label === 'function' ? axis.label(u, ai) : axis.label;
      if (ori === 0) {
        out.push(el('text', {
          class: 'axis-label', x: n2(box.left + box.width / 2), y: n2(baseY(lpos, lsize, side === 2 ? 'top' : 'bottom')),
          'text-anchor': 'middle', 'font-size': lsize, 'font-weight': 'bold', fill: color,
        }, esc(label)));
      } else {
        // Rotated a quarter turn, read from below, as uPlot draws it.
        const cy = box.top + box.height / 2;
        out.push(el('text', {
          class: 'axis-label', x: 0, y: n2(-lsize * 0.2), transform: `translate(${n2(lpos)},${n2(cy)}) rotate(${side === 3 ? -90 : 90})`,
          'text-anchor': 'middle', 'font-size': lsize, 'font-weight': 'bold', fill: color,
        }, esc(label)));
      }
    }
    out.push('</g>');
  });
  out.push('</g>');
  return out.join('\n');
}

export async function exportPlot(entry, kind) {
  const name = fileName(entry.spec.title, kind);
  if (kind === 'png') download(name, await plotPng(entry));
  else if (kind === 'svg') download(name, plotSvg(entry), 'image/svg+xml');
  else download(name, plotCsv(entry), 'text/csv');
}

// ---- tables ---------------------------------------------------------------

// A table's cells as a grid of texts, header rows first (the caption is
// not a row): a cell spanning columns or rows is repeated in each, and
// every row is padded to the widest, so each record has the same width.
export function tableCells(table) {
  const grid = [];
  [...table.rows].forEach((tr, r) => {
    grid[r] ??= [];
    let c = 0;
    for (const cell of tr.cells) {
      while (grid[r][c] !== undefined) c++;
      const text = cell.textContent.trim();
      const cs = Math.max(1, cell.colSpan || 1);
      const rs = Math.max(1, Math.min(cell.rowSpan || 1, table.rows.length - r));
      for (let dr = 0; dr < rs; dr++) {
        grid[r + dr] ??= [];
        for (let dc = 0; dc < cs; dc++) grid[r + dr][c + dc] = text;
      }
      c += cs;
    }
  });
  const width = Math.max(0, ...grid.map((row) => row.length));
  return grid.map((row) => Array.from({ length: width }, (_, i) => row[i] ?? ''));
}

// A table element's cells as RFC 4180 CSV (CRLF line ends).
export function tableCsv(table) {
  return tableCells(table).map(csvRecord).map((line) => `${line}\r\n`).join('');
}

// A button that downloads the CSV getText() resolves to, as filename.
// onError(e) is called when getText throws (an ApiError).
export function csvButton(label, filename, getText, onError) {
  return h('button', {
    type: 'button', class: 'small', dataset: { export: 'csv' },
    onclick: async () => {
      try {
        download(filename, await getText(), 'text/csv');
      } catch (e) {
        if (onError) onError(e);
        else throw e;
      }
    },
  }, label);
}

// A button that saves table (an element) as CSV, named after its caption
// (or title), for a panel to put beside the table.
export function tableButton(table, title, label = 'CSV') {
  const name = title ?? table.caption?.textContent ?? table.dataset.table ?? 'table';
  return h('button', {
    type: 'button', class: 'small', dataset: { export: 'csv' },
    'aria-label': `Download this table (${name}) as CSV`,
    onclick: () => download(fileName(name, 'csv'), tableCsv(table), 'text/csv'),
  }, label);
}

// For a reader of the page (and the browser tests): the exports and the
// plot function, so a test can draw sample figures of every kind.  main.js
// makes window.potholed after this module is evaluated, hence the wait.
Promise.resolve().then(() => {
  if (window.potholed) window.potholed.exportApi = { plotCsv, plotPng, plotSvg, tableCsv, tableCells, tableButton, fileName, plot };
});
