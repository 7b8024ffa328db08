// main: the dashboard.  Builds the form, reads the daemon's contract to
// learn what it offers, sends the requests, and draws the answers: tables,
// the curves of the paper's Figs. 6 to 11 per contact, the time history
// of POST /simulate when the daemon has it, and an overlay of a second
// vehicle.  Every number shown is the API's.

import './style.css';
import { h, field, fmt } from './dom.js';
import { FieldMap, numberOf } from './request.js';
import { VehicleEditor } from './vehicle-editor.js';
import { RoadEditor } from './road-editor.js';
import { PRESETS } from './presets.js';
import { call, coefficients, ApiError, setToken, featuresOf } from './api.js';
import { plot, noPlot, clearPlots, plotted } from './plots.js';
import { modesTable, harmonicsTable, summary } from './tables.js';

const $ = (id) => document.getElementById(id);

const state = {
  features: { simulate: false, damping: false, csv: false },
  generation: 0,
  requests: {},  // the last request documents sent, by name
  responses: {}, // and their answers
};
// For a reader of the page (and the browser tests): what was sent, what
// came back, and what each plot holds.
window.potholed = { state, plotted };

function setState(s) {
  document.body.dataset.state = s;
}

// ---- the form ------------------------------------------------------------

const vehicles = $('vehicles');
const editorA = new VehicleEditor('A', { defaultPreset: 'quarter-steel', onPreset: (key) => presetChosen(key) });
const editorB = new VehicleEditor('B', { defaultPreset: 'quarter-air', onPreset: () => { if (overlay.checked) compute(); } });
const overlay = h('input', { type: 'checkbox', id: 'overlay' });
const overlayBox = h('div', { class: 'overlay-choice' }, overlay,
  h('label', { for: 'overlay' }, 'Overlay vehicle B on the same plots (dashed), over the same road at the same speed'));
vehicles.append(editorA.root, overlayBox, editorB.root);
editorB.root.hidden = true;
overlay.addEventListener('change', () => {
  editorB.root.hidden = !overlay.checked;
  compute();
});

const road = new RoadEditor($('irregularities'), $('add-irregularity'), $('road-err'));

const passage = {
  speed: field('Speed v', { unit: 'm/s' }),
  tolerance: field('Frequency tolerance', { value: '0.01', help: 'modes this close (relative) form one harmonic' }),
  bvMin: field('b/v curves: from', { unit: 's' }),
  bvMax: field('b/v curves: to', { unit: 's' }),
  bvPoints: field('b/v curves: points', { inputmode: 'numeric' }),
  spMin: field('Speed curves: from', { unit: 'm/s' }),
  spMax: field('Speed curves: to', { unit: 'm/s' }),
  spPoints: field('Speed curves: points', { inputmode: 'numeric' }),
};
const passageError = h('span', { class: 'error', 'data-role': 'error' });
$('passage-fields').append(...Object.values(passage).map((f) => f.wrap));
$('passage').append(passageError);

const historyOn = h('input', { type: 'checkbox', id: 'history-on', checked: true });
const history = {
  duration: field('Duration, from the leading contact reaching the road', { unit: 's', value: '2' }),
  rate: field('Sample rate', { unit: 'Hz', value: '1000' }),
};
$('history-grid').append(h('div', { class: 'field' }, historyOn, h('label', { for: 'history-on' }, 'Compute the time history')),
  history.duration.wrap, history.rate.wrap);

function setPassage(p) {
  road.set(p.road);
  passage.speed.input.value = p.speed;
  passage.bvMin.input.value = p.curves.b_over_v.min;
  passage.bvMax.input.value = p.curves.b_over_v.max;
  passage.bvPoints.input.value = p.curves.b_over_v.points;
  passage.spMin.input.value = p.curves.speed.min;
  passage.spMax.input.value = p.curves.speed.max;
  passage.spPoints.input.value = p.curves.speed.points;
}

function presetChosen(key) {
  setPassage(PRESETS[key]);
  compute();
}

// One request document (for vehicle editor ed), with its pointer map.
function buildRequest(ed) {
  const map = new FieldMap();
  map.add('', { input: null, error: null });
  const v = ed.read(map);
  if (v.error) return { error: v.error, map };
  const r = road.read(map);
  if (r.error) return { error: r.error, map };
  const body = { vehicle: v.vehicle, irregularity: r.irregularity };
  const add = (key, f, pointer, target = body) => {
    const val = numberOf(f.input.value);
    map.add(pointer, f);
    if (val !== undefined) target[key] = val;
  };
  add('speed', passage.speed, '/speed');
  add('frequency_tolerance', passage.tolerance, '/frequency_tolerance');
  map.add('/curves', { input: null, error: passageError });
  const curves = {};
  // The API draws b/v curves for one irregularity only.
  if (road.single) {
    curves.b_over_v = {};
    map.add('/curves/b_over_v', passage.bvMin);
    add('min', passage.bvMin, '/curves/b_over_v/min', curves.b_over_v);
    add('max', passage.bvMax, '/curves/b_over_v/max', curves.b_over_v);
    add('points', passage.bvPoints, '/curves/b_over_v/points', curves.b_over_v);
  }
  curves.speed = {};
  map.add('/curves/speed', passage.spMin);
  add('min', passage.spMin, '/curves/speed/min', curves.speed);
  add('max', passage.spMax, '/curves/speed/max', curves.speed);
  add('points', passage.spPoints, '/curves/speed/points', curves.speed);
  body.curves = curves;
  return { body, map };
}

function simulateRequest(req, map) {
  const body = { vehicle: req.vehicle, irregularity: req.irregularity, speed: req.speed };
  for (const [key, f, pointer] of [['duration', history.duration, '/duration'], ['sample_rate', history.rate, '/sample_rate']]) {
    const val = numberOf(f.input.value);
    map.add(pointer, f);
    if (val !== undefined) body[key] = val;
  }
  return body;
}

// ---- errors by their fields ----------------------------------------------

function clearErrors() {
  for (const el of document.querySelectorAll('[data-role="error"]')) el.textContent = '';
  for (const el of document.querySelectorAll('[aria-invalid="true"]')) el.removeAttribute('aria-invalid');
  const box = $('problem');
  box.hidden = true;
  box.replaceChildren();
}

function markError(slot, message) {
  if (slot.error) {
    slot.error.textContent = slot.error.textContent ? `${slot.error.textContent}; ${message}` : message;
  }
  slot.input?.setAttribute('aria-invalid', 'true');
}

// Shows a problem document: each item by the field its pointer names, the
// title and detail (and whatever has no field) in the alert above.
function showProblem(label, problem, map, status) {
  const box = $('problem');
  const loose = [];
  for (const item of problem?.errors ?? []) {
    const found = map.locate(item.pointer);
    // A field that stands for a whole subtree (the matrices editor, the
    // vehicle) is told which member is at fault.
    if (found?.slot.error) markError(found.slot, found.exact ? item.message : `${item.pointer}: ${item.message}`);
    else loose.push(item);
  }
  box.append(h('p', {}, h('strong', {}, `${label}: ${problem?.title ?? `HTTP ${status}`}. `), problem?.detail ?? ''),
    loose.length ? h('ul', {}, loose.map((i) => h('li', {}, `${i.pointer || '(document)'}: ${i.message}`))) : null);
  box.hidden = false;
  if (status === 401) $('auth').hidden = false;
}

function focusFirstInvalid() {
  const el = document.querySelector('#request [aria-invalid="true"]');
  if (el && !el.closest('[hidden]')) el.focus();
}

// ---- the answers -----------------------------------------------------------

function harmonicLabel(name, res, k) {
  return `${name} h${k + 1} ${fmt(res.harmonics[k].frequency_hz, 4)} Hz`;
}

// The curves of one quantity of every vehicle at contact p.
function curvesOf(runs, get, marker) {
  const out = [];
  for (const { name, res } of runs) {
    res.harmonics.forEach((hm, k) => {
      const y = get(res, k);
      if (!y) return;
      out.push({ label: harmonicLabel(name, res, k), y, marker: marker(hm), color: k, dash: name === 'B', vehicle: name, harmonic: k });
    });
  }
  return out;
}

function drawCurves(runs, req) {
  const box = $('curves');
  box.replaceChildren(h('h2', {}, 'Curves against b/v and against speed (Figs. 6 to 11)'));
  const m = Math.max(...runs.map((r) => r.res.contacts));
  const first = runs[0].res;
  const single = !Array.isArray(req.irregularity);
  const bv = single ? (req.irregularity.width ?? (req.irregularity.x ? req.irregularity.x.at(-1) - req.irregularity.x[0] : null)) / req.speed : null;
  for (let p = 0; p < m; p++) {
    const at = runs.filter((r) => p < r.res.contacts);
    const sec = h('section', { class: 'contact', dataset: { contact: p + 1 } },
      h('h3', {}, `Contact ${p + 1} (l = ${fmt(first.contact_positions[p] ?? runs.find((r) => p < r.res.contacts).res.contact_positions[p])} m)`));
    const grid = h('div', { class: 'plots' });
    sec.append(grid);
    box.append(sec);
    const c = (r) => r.curves ?? {};
    const bvx = c(at[0].res).b_over_v;
    const spx = c(at[0].res).speed;
    const tag = `c${p + 1}`;
    const phi = bvx ? curvesOf(at, (r, k) => c(r).phi?.[k], (hm) => hm.phi) : [];
    if (!bvx) noPlot(grid, 'Phi_j against b/v', 'The API draws b/v curves for a single irregularity only.');
    else if (!phi.length) noPlot(grid, 'Phi_j against b/v', 'Phi is not defined for a damped vehicle.');
    else plot(grid, { name: `${tag}-phi`, title: `Phi_j against b/v (the same at every contact), marker at b/v = ${fmt(bv)} s`, xLabel: 'b/v (s)', yLabel: 'Phi_j', x: bvx, curves: phi, markerX: bv });
    const cbv = bvx ? curvesOf(at, (r, k) => c(r).coefficients_vs_b_over_v?.[k]?.[p], (hm) => hm.coefficients[p]) : [];
    if (!bvx) noPlot(grid, `Coefficients against b/v, contact ${p + 1}`, 'The API draws b/v curves for a single irregularity only.');
    else plot(grid, { name: `${tag}-coef-bv`, title: `Coefficients C_j against b/v at v = ${fmt(req.speed)} m/s, contact ${p + 1}`, xLabel: 'b/v (s)', yLabel: 'C_j (N)', x: bvx, curves: cbv, markerX: bv });
    const alpha = spx ? curvesOf(at, (r, k) => c(r).alpha?.[k]?.[p], (hm) => hm.alpha?.[p] ?? null) : [];
    if (!spx) noPlot(grid, `alpha_j against speed, contact ${p + 1}`, 'No speed curves were asked for.');
    else if (!alpha.length) noPlot(grid, `alpha_j against speed, contact ${p + 1}`, 'alpha is defined for one undamped irregularity only.');
    else plot(grid, { name: `${tag}-alpha`, title: `alpha_j against speed, contact ${p + 1}, marker at v = ${fmt(req.speed)} m/s`, xLabel: 'v (m/s)', yLabel: 'alpha_j (N)', x: spx, curves: alpha, markerX: req.speed });
    const csp = spx ? curvesOf(at, (r, k) => c(r).coefficients_vs_speed?.[k]?.[p], (hm) => hm.coefficients[p]) : [];
    if (spx) plot(grid, { name: `${tag}-coef-speed`, title: `Coefficients C_j against speed${single ? ` at b = ${fmt(bv * req.speed)} m` : ''}, contact ${p + 1}`, xLabel: 'v (m/s)', yLabel: 'C_j (N)', x: spx, curves: csp, markerX: req.speed });
  }
}

function drawTables(runs) {
  const box = $('tables');
  box.replaceChildren();
  for (const { name, res } of runs) {
    box.append(h('section', { class: 'vehicle-results', dataset: { vehicle: name } },
      h('h3', {}, `Vehicle ${name}`), summary(name, res),
      h('div', { class: 'scroll' }, modesTable(name, res)),
      h('div', { class: 'scroll' }, harmonicsTable(name, res))));
  }
}

// The static load of contact p of one vehicle: the /simulate answer's,
// else that of its /coefficients answer (the same vehicle), else null (a
// `matrices` vehicle without gravity DOFs).
function staticLoad(s, p) {
  return s.sim.static_contact_forces?.[p] ?? s.res?.static_contact_forces?.[p] ?? null;
}

// Total tyre loads: static + dynamic, sample by sample (the dynamic load
// is positive in compression, so it adds to the static load).
function totals(s, p) {
  const st = staticLoad(s, p);
  if (st === null) return null;
  const dyn = s.sim.contact_forces[p];
  return s.sim.loads === 'total' ? dyn.slice() : dyn.map((f) => st + f);
}

function drawHistory(sims) {
  const box = $('history');
  box.replaceChildren();
  if (!sims.length) return;
  box.append(h('h2', {}, 'Tyre loads in time (POST /simulate)'));
  const m = Math.max(...sims.map((s) => s.sim.contact_forces.length));
  const rows = [];
  for (const s of sims) {
    s.sim.peak_force.forEach((f, p) => {
      const tot = totals(s, p);
      const least = tot ? Math.min(...tot) : null;
      rows.push(h('tr', {}, h('th', { scope: 'row' }, `${s.name}, contact ${p + 1}`), h('td', {}, fmt(f)), h('td', {}, fmt(s.sim.peak_time[p])),
        h('td', {}, fmt(staticLoad(s, p))), h('td', { class: least !== null && least < 0 ? 'lift-off' : '' }, fmt(least)),
        h('td', {}, fmt(s.sim.dynamic_load_coefficient?.[p] ?? null))));
    });
  }
  box.append(h('table', { class: 'data', dataset: { table: 'peaks' } }, h('caption', {}, 'Dynamic and total tyre loads over the history (compression positive)'),
    h('thead', {}, h('tr', {}, ['Vehicle, contact', 'Largest |dynamic load| (N)', 'At t (s)', 'Static load (N)', 'Least total load (N)', 'Dynamic load coefficient'].map((c) => h('th', { scope: 'col' }, c)))),
    h('tbody', {}, rows)));
  const grid = h('div', { class: 'plots' });
  box.append(grid);
  for (let p = 0; p < m; p++) {
    const here = sims.filter((s) => p < s.sim.contact_forces.length);
    const curves = here.map((s, k) => ({
      label: `${s.name} contact ${p + 1}`, y: s.sim.contact_forces[p], color: k, dash: s.name === 'B', vehicle: s.name,
    }));
    plot(grid, { name: `c${p + 1}-history`, title: `Dynamic tyre load at contact ${p + 1} against time (compression positive)`, xLabel: 't (s)', yLabel: 'F (N)', x: sims[0].sim.time, curves, markerX: null });
    const withTotals = here.map((s, k) => ({ s, k, tot: totals(s, p) })).filter((c) => c.tot);
    if (!withTotals.length) {
      noPlot(grid, `Total tyre load at contact ${p + 1}`, 'The vehicle gives no gravity DOFs, so its static loads are not known.');
      continue;
    }
    const tcurves = withTotals.flatMap(({ s, k, tot }) => [
      { label: `${s.name} total, contact ${p + 1}`, y: tot, color: k, dash: s.name === 'B', vehicle: s.name },
      { label: `${s.name} static, contact ${p + 1}`, y: tot.map(() => staticLoad(s, p)), color: 7, dash: true, vehicle: s.name },
    ]);
    plot(grid, {
      name: `c${p + 1}-total`,
      title: `Total tyre load at contact ${p + 1} against time: static + dynamic; shaded where the tyre would leave the road`,
      xLabel: 't (s)', yLabel: 'total load (N)', x: sims[0].sim.time, curves: tcurves, markerX: null,
      shade: tcurves.map((c, i) => (c.label.includes(' total,') ? i : -1)).filter((i) => i >= 0),
    });
  }
}

// ---- computing -------------------------------------------------------------

async function compute() {
  const gen = ++state.generation;
  clearErrors();
  const runs = [{ name: 'A', ed: editorA }];
  if (overlay.checked) runs.push({ name: 'B', ed: editorB });
  for (const r of runs) {
    Object.assign(r, buildRequest(r.ed));
    if (r.error) {
      markError(r.error[0], r.error[1]);
      $('status').textContent = `Vehicle ${r.name}: ${r.error[1]}`;
      setState('error');
      focusFirstInvalid();
      return;
    }
  }
  setState('busy');
  $('status').textContent = 'Computing...';
  const t0 = performance.now();
  const wantHistory = state.features.simulate && historyOn.checked;
  const answers = await Promise.allSettled(runs.map((r) => coefficients(r.body)));
  const sims = wantHistory
    ? await Promise.allSettled(runs.map((r) => call('/simulate', simulateRequest(r.body, r.map))))
    : [];
  if (gen !== state.generation) return; // a newer request is on its way
  state.requests = Object.fromEntries(runs.map((r) => [r.name, r.body]));
  state.responses = {};
  let failed = false;
  answers.forEach((a, i) => {
    if (a.status === 'fulfilled') state.responses[runs[i].name] = a.value;
    else {
      failed = true;
      showProblem(`Vehicle ${runs[i].name}`, a.reason instanceof ApiError ? a.reason.problem : null, runs[i].map, a.reason.status);
    }
  });
  sims.forEach((s, i) => {
    if (s.status === 'rejected') {
      failed = true;
      showProblem(`Time history of vehicle ${runs[i].name}`, s.reason instanceof ApiError ? s.reason.problem : null, runs[i].map, s.reason.status);
    }
  });
  clearPlots();
  const ok = runs.filter((r) => state.responses[r.name]).map((r) => ({ name: r.name, res: state.responses[r.name] }));
  if (ok.length && !failed) {
    drawTables(ok);
    drawCurves(ok, runs[0].body);
    drawHistory(sims.map((s, i) => ({ name: runs[i].name, sim: s.value, res: state.responses[runs[i].name] })).filter((s) => s.sim));
    $('status').textContent = `Computed ${ok.map((r) => `vehicle ${r.name} (${r.res.harmonics.length} harmonics, cache ${r.res.cache})`).join(' and ')} in ${Math.round(performance.now() - t0)} ms.`;
  } else {
    $('tables').replaceChildren();
    $('curves').replaceChildren();
    $('history').replaceChildren();
    $('status').textContent = 'The API refused the request: see the messages by the fields.';
    focusFirstInvalid();
  }
  document.getElementById('results').dataset.generation = String(gen);
  setState(failed ? 'error' : 'done');
}

async function downloadCsv() {
  const r = buildRequest(editorA);
  clearErrors();
  if (r.error) {
    markError(r.error[0], r.error[1]);
    return;
  }
  try {
    const text = await coefficients(r.body, { accept: 'text/csv' });
    const url = URL.createObjectURL(new Blob([text], { type: 'text/csv' }));
    const a = h('a', { href: url, download: 'potholed-vehicle-A.csv' });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
    $('status').textContent = 'CSV of vehicle A downloaded.';
  } catch (e) {
    showProblem('CSV of vehicle A', e.problem, r.map, e.status);
  }
}

// ---- start -----------------------------------------------------------------

async function detect() {
  try {
    const spec = await call('/openapi.yaml');
    state.features = featuresOf(spec);
    $('auth').hidden = true;
  } catch (e) {
    if (e.status === 401) {
      $('auth').hidden = false;
      $('features').textContent = 'The daemon needs a bearer token: enter it above.';
      return false;
    }
    state.features = { simulate: false, damping: false, csv: false };
  }
  const f = state.features;
  editorA.setDamping(f.damping);
  editorB.setDamping(f.damping);
  $('history-fields').hidden = !f.simulate;
  $('download-csv').hidden = !f.csv;
  $('features').textContent = `This daemon offers POST /coefficients${f.csv ? ' (JSON and CSV)' : ''}; ` +
    `time histories (POST /simulate): ${f.simulate ? 'yes' : 'not offered by this daemon'}; ` +
    `damped vehicles: ${f.damping ? 'yes' : 'not offered by this daemon'}.`;
  document.body.dataset.simulate = String(f.simulate);
  document.body.dataset.damping = String(f.damping);
  return true;
}

$('request').addEventListener('submit', (ev) => {
  ev.preventDefault();
  compute();
});
$('download-csv').addEventListener('click', downloadCsv);
$('compare-steel-air').addEventListener('click', () => {
  editorA.applyPreset('quarter-steel', false);
  editorB.applyPreset('quarter-air', false);
  setPassage(PRESETS['quarter-steel']);
  overlay.checked = true;
  editorB.root.hidden = false;
  compute();
});
$('auth').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  setToken($('token').value.trim());
  if (await detect()) compute();
});

setPassage(PRESETS['quarter-steel']);
detect().then((ok) => (ok ? compute() : setState('error')));
