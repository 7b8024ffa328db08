// plots: every chart is uPlot's (pinned in tools/package-lock.json, built
// into the binary): one series a curve, the legend as hover read-out,
// linear or log axes, a point on each curve at the current (b, v), bands
// (the peak bound), stems (a spectrum), vertical marks (the bridge's
// frequencies), shaded stretches (lift-off), and the PNG, SVG and CSV
// export of each (export.js).  What is here is only uPlot's configuration
// and its keyboard cursor.

import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { h, fmt, newId } from './dom.js';
import { exportPlot } from './export.js';

export const COLORS = ['#1b5e8a', '#c0392b', '#2e7d32', '#8e44ad', '#d35400', '#00838f', '#6d4c41', '#455a64'];
// The dash of vehicle k of a fleet (A solid, B dashed, ...).
export const DASHES = [null, [6, 4], [2, 3], [10, 3, 2, 3], [1, 5]];

// name -> {u, spec, markerIndex, x}: what the page plots, for a reader
// (and the browser tests) to check against the API's numbers.
export const plotted = {};

// The x array with the marker's x inserted (unless it is on the grid),
// and each curve's y with the marker's value there.
function withMarker(x, curves, markerX) {
  const xs = x.slice();
  const ys = curves.map((c) => c.y.slice());
  if (markerX === null || markerX === undefined) return { xs, ys, markerIndex: null };
  let i = xs.findIndex((v) => v >= markerX);
  if (i < 0) i = xs.length;
  if (xs[i] !== markerX) {
    xs.splice(i, 0, markerX);
    curves.forEach((c, k) => ys[k].splice(i, 0, c.marker ?? null));
  }
  return { xs, ys, markerIndex: i };
}

// The x intervals where curve k of the plot is below zero (the tyre has
// left the road), each from the first sample below to the last.
export function belowZero(x, y) {
  const out = [];
  let start = null;
  for (let i = 0; i < y.length; i++) {
    const below = y[i] !== null && y[i] < 0;
    if (below && start === null) start = i;
    if (!below && start !== null) {
      out.push([x[start], x[i - 1]]);
      start = null;
    }
  }
  if (start !== null) out.push([x[start], x[y.length - 1]]);
  return out;
}

// A uPlot hook that shades the intervals (x0, x1) across the plot.
function shadeHook(intervals) {
  return (u) => {
    const { ctx, bbox } = u;
    ctx.save();
    ctx.fillStyle = 'rgba(192, 57, 43, 0.18)';
    for (const [x0, x1] of intervals) {
      const a = u.valToPos(x0, 'x', true);
      const b = u.valToPos(x1, 'x', true);
      ctx.fillRect(Math.min(a, b), bbox.top, Math.max(Math.abs(b - a), 2), bbox.height);
    }
    ctx.restore();
  };
}

// A uPlot hook that draws a dashed vertical line at each mark's x, with
// its label at the top.
function vlineHook(marks) {
  return (u) => {
    const { ctx, bbox } = u;
    ctx.save();
    ctx.strokeStyle = '#7b1fa2';
    ctx.fillStyle = '#7b1fa2';
    ctx.setLineDash([4, 3]);
    ctx.lineWidth = devicePixelRatio;
    ctx.font = `${11 * devicePixelRatio}px sans-serif`;
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
    for (const m of marks) {
      const x = u.valToPos(m.x, 'x', true);
      if (x < bbox.left || x > bbox.left + bbox.width) continue;
      ctx.beginPath();
      ctx.moveTo(x, bbox.top);
      ctx.lineTo(x, bbox.top + bbox.height);
      ctx.stroke();
      const left = markLabelLeft(x, ctx.measureText(m.label).width, bbox.left + bbox.width);
      ctx.textAlign = left ? 'right' : 'left';
      ctx.fillText(m.label, x + (left ? -3 : 3) * devicePixelRatio, bbox.top + 12 * devicePixelRatio);
    }
    ctx.restore();
  };
}

// Stems: a vertical line from the axis (0, or the bottom of a log axis)
// to each value, and the value's point.
function stemPaths(u, si, i0, i1) {
  const stroke = new Path2D();
  const ys = u.data[si];
  const min = u.scales.y.min;
  const base = u.valToPos(u.scales.y.distr === 3 ? min : Math.max(min, Math.min(0, u.scales.y.max)), 'y', true);
  for (let i = i0; i <= i1; i++) {
    if (ys[i] === null || ys[i] === undefined) continue;
    const x = u.valToPos(u.data[0][i], 'x', true);
    stroke.moveTo(x, base);
    stroke.lineTo(x, u.valToPos(ys[i], 'y', true));
  }
  return { stroke, fill: null, clip: null, flags: 0 };
}

// A tick label: 3 significant digits, 2e6 rather than 2000000; null (a
// log axis's unlabelled minor tick) stays null.
export function tick(v) {
  if (v === null || v === undefined) return null;
  const a = Math.abs(v);
  if (a >= 1e5 || (a > 0 && a < 1e-3)) return Number(v.toPrecision(3)).toExponential().replace('e+', 'e');
  return fmt(v, 3);
}

// Where a mark's label goes: right of its line, or left of it when it
// would run past the plot's right edge.
export function markLabelLeft(x, textWidth, right) {
  return x + 3 + textWidth > right;
}

function options(spec, width, markerIndex, shaded) {
  const log = (on) => (on ? { distr: 3 } : { distr: 1 });
  const draw = [];
  if (shaded.length) draw.push(shadeHook(shaded));
  if (spec.vlines?.length) draw.push(vlineHook(spec.vlines));
  // A band: curves with band: 'hi' and band: 'lo' (in that order) enclose
  // a filled region.
  const bands = [];
  spec.curves.forEach((c, k) => {
    if (c.band === 'hi') {
      const lo = spec.curves.findIndex((d, j) => j > k && d.band === 'lo');
      if (lo > k) bands.push({ series: [k + 1, lo + 1], fill: 'rgba(27, 94, 138, 0.12)' });
    }
  });
  return {
    hooks: draw.length ? { drawAxes: draw } : {},
    bands,
    width,
    height: 260,
    // spec.fromZero: the x axis starts at 0 (a spectrum), with room after
    // the last stem.
    scales: {
      x: { time: false, ...log(spec.logX), ...(spec.fromZero && !spec.logX ? { range: (u, min, max) => [0, max * 1.06 || 1] } : {}) },
      y: log(spec.logY),
    },
    axes: [
      // A log axis leaves its minor ticks unlabelled (null).
      { label: spec.xLabel, values: (u, vals) => vals.map(tick) },
      { label: spec.yLabel, size: 64, values: (u, vals) => vals.map(tick) },
    ],
    legend: { live: true },
    cursor: { focus: { prox: 16 } },
    series: [
      { label: spec.xLabel, value: (u, v) => fmt(v) },
      ...spec.curves.map((c, k) => ({
        label: c.label,
        stroke: c.band ? 'rgba(27, 94, 138, 0.45)' : COLORS[(c.color ?? k) % COLORS.length],
        width: c.band || c.thin ? 1 : 1.5,
        dash: Array.isArray(c.dash) ? c.dash : c.dash ? [6, 4] : undefined,
        spanGaps: !spec.stems,
        value: (u, v) => fmt(v),
        ...(spec.stems ? { paths: stemPaths } : {}),
        points: spec.stems ? { show: true, size: 7, fill: COLORS[(c.color ?? k) % COLORS.length] } : {
          show: false,
          size: 9,
          fill: COLORS[(c.color ?? k) % COLORS.length],
          filter: () => (markerIndex === null ? null : [markerIndex]),
        },
      })),
    ],
  };
}

// The chart's width: its figure's, less the padding; 520 px while the
// figure is hidden (it is drawn again when it is shown).
function plotWidth(root) {
  const w = root.clientWidth ? root.clientWidth - 18 : 520;
  return Math.max(240, Math.min(900, w));
}

function draw(entry) {
  const { spec, root } = entry;
  let { xs, ys, markerIndex } = withMarker(spec.x, spec.curves, spec.markerX);
  // A log x axis has no place for x <= 0 (a time history from t = 0):
  // those samples are left out, or uPlot's log scale finds no range and
  // draws nothing at all.
  if (spec.logX && xs.some((v) => !(v > 0))) {
    const keep = xs.map((v, i) => (v > 0 ? i : -1)).filter((i) => i >= 0);
    markerIndex = markerIndex === null || !(xs[markerIndex] > 0) ? null : keep.indexOf(markerIndex);
    xs = keep.map((i) => xs[i]);
    ys = ys.map((y) => keep.map((i) => y[i]));
  }
  // A log y axis has no place for zero or negative values: they are gaps.
  const data = [xs, ...ys.map((y) => (spec.logY ? y.map((v) => (v > 0 ? v : null)) : y))];
  entry.u?.destroy();
  const width = plotWidth(root);
  // spec.shade: the curves whose stretches below zero are shaded.
  entry.shaded = (spec.shade ?? []).flatMap((k) => belowZero(xs, ys[k]));
  entry.u = new uPlot(options(spec, width, markerIndex, entry.shaded), data, entry.chart);
  entry.markerIndex = markerIndex;
  entry.x = xs;
  entry.index = markerIndex ?? 0;
}

// Moves the read-out along the curve with the arrow keys (Home, End).
function onKey(entry, ev) {
  const { u } = entry;
  const n = u.data[0].length;
  const step = ev.shiftKey ? 10 : 1;
  let i = u.cursor.idx ?? entry.index;
  if (ev.key === 'ArrowRight') i = Math.min(n - 1, i + step);
  else if (ev.key === 'ArrowLeft') i = Math.max(0, i - step);
  else if (ev.key === 'Home') i = 0;
  else if (ev.key === 'End') i = n - 1;
  else if (ev.key === 'm' || ev.key === 'M') i = entry.markerIndex ?? i;
  else return;
  ev.preventDefault();
  entry.index = i;
  const first = u.data.slice(1).map((s) => s[i]).find((v) => v !== null && v !== undefined);
  u.setCursor({
    left: u.valToPos(u.data[0][i], 'x'),
    top: first === undefined ? u.bbox.height / 2 / devicePixelRatio : u.valToPos(first, 'y'),
  });
}

// A figure with its caption, its axis switches and the chart.
// spec: {name, title, xLabel, yLabel, x, curves: [{label, y, marker,
// color, dash}], markerX, logX, logY, note, shade: [curve indices whose
// stretches below zero are shaded]}
export function plot(container, spec) {
  const id = newId('plot');
  const chart = h('div', {
    class: 'chart', tabindex: 0, role: 'group',
    'aria-label': `${spec.title}. Arrow keys move the read-out along the curves, Home and End go to the ends, M to the current point.`,
    'aria-describedby': `${id}-cap`,
  });
  const entry = { spec, chart, u: null };
  const toggle = (axis, label) => {
    const cid = newId('log');
    const box = h('input', { type: 'checkbox', id: cid, checked: spec[axis] });
    box.addEventListener('change', () => {
      spec[axis] = box.checked;
      draw(entry);
    });
    return h('span', { class: 'toggle' }, box, h('label', { for: cid }, label));
  };
  const root = h('figure', { class: 'plot', dataset: { plot: spec.name } },
    h('figcaption', { id: `${id}-cap` }, spec.title, spec.note ? h('span', { class: 'note' }, ` ${spec.note}`) : null),
    h('div', { class: 'toggles' }, spec.noLog ? null : [toggle('logX', 'log x'), toggle('logY', 'log y')],
      h('span', { class: 'exports' }, ['png', 'svg', 'csv'].map((kind) => h('button', {
        type: 'button', class: 'small', dataset: { export: kind },
        'aria-label': `Download this plot (${spec.title}) as ${kind.toUpperCase()}`,
        onclick: () => exportPlot(entry, kind),
      }, kind.toUpperCase())))),
    chart);
  entry.root = root;
  container.append(root);
  chart.addEventListener('keydown', (ev) => onKey(entry, ev));
  draw(entry);
  plotted[spec.name] = entry;
  return entry;
}

// Draws again, at its width now, every plot inside container (a panel
// that was hidden when its plots were made).
export function redrawIn(container) {
  for (const e of Object.values(plotted)) {
    if (container.contains(e.root) && e.u && Math.abs(e.u.width - plotWidth(e.root)) > 2) draw(e);
  }
}

// Removes the plots inside container (all plots without one).
export function clearPlots(container) {
  for (const k of Object.keys(plotted)) {
    if (container && !container.contains(plotted[k].root)) continue;
    plotted[k].u?.destroy();
    delete plotted[k];
  }
}

