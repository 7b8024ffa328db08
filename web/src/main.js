// main: the dashboard.  Builds the scenario panel (a fleet of up to five
// vehicles, the road, the passage), reads the daemon's contract to learn
// what it offers, sends the requests, and hands the answers to the result
// panels: the overview, the loads in time, the spectrum, the curves of the
// paper's Figs. 6 to 11, the bridge and the study.  Every number shown is
// the API's.  The whole scenario lives in the page's URL fragment.

import './style.css';
import { h, field } from './dom.js';
import { FieldMap } from './request.js';
import { numberOf } from './request.js';
import { VehicleEditor } from './vehicle-editor.js';
import { RoadEditor } from './road-editor.js';
import { PRESETS } from './presets.js';
import { call, coefficients, ApiError, setToken, featuresOf } from './api.js';
import { plotted } from './plots.js';
import { ctx } from './context.js';
import { units, speedField, unitSwitch } from './units.js';
import { makeTabs, showTab, currentTab } from './tabs.js';
import { drawOverview, drawLoads, drawSpectrum, drawCurves, clearViews, viewOptions } from './views.js';
import { readFragment, writeFragment } from './share.js';
import { mount as mountBridge } from './bridge-panel.js';
import { mount as mountStudy } from './study-panel.js';

const $ = (id) => document.getElementById(id);

const MAX_VEHICLES = 5;
const NAMES = ['A', 'B', 'C', 'D', 'E'];
// The preset a new vehicle starts with, by its place in the fleet.
const NEXT_PRESET = ['quarter-steel', 'quarter-air', 'half-car', 'truck-3', 'tractor-semitrailer'];

const state = {
  features: { simulate: false, damping: false, csv: false },
  generation: 0,
  requests: {}, // the last request documents sent, by vehicle name
  responses: {}, // and their answers
  simulations: {},
};
// For a reader of the page (and the browser tests): what was sent, what
// came back, and what each plot holds.
window.potholed = { state, plotted, ctx, units };

function setState(s) {
  document.body.dataset.state = s;
}

// ---- the fleet -----------------------------------------------------------

const fleet = [];
const vehiclesBox = $('vehicles');
const fleetList = h('div', { class: 'fleet' });
const addVehicle = h('button', { type: 'button', id: 'add-vehicle' }, 'Add a vehicle to compare');
vehiclesBox.append(fleetList, addVehicle);

function presetLabel(key) {
  return key ? PRESETS[key].label : 'custom';
}

// Adds vehicle (a preset key, or a vehicle document) to the fleet.
function addToFleet({ preset, vehicle } = {}) {
  const name = NAMES.find((n) => !fleet.some((v) => v.name === n));
  const editor = new VehicleEditor(name, { defaultPreset: preset ?? '', onPreset: (key) => presetChosen(name, key) });
  editor.setDamping(state.features.damping);
  if (!preset && vehicle) editor.setVehicle(vehicle);
  const summary = h('summary', {}, h('span', { class: 'vehicle-name' }, `Vehicle ${name}`), ' ', h('span', { class: 'vehicle-preset' }, presetLabel(preset)));
  const remove = h('button', {
    type: 'button', class: 'remove', 'aria-label': `Remove vehicle ${name}`,
    onclick: () => removeFromFleet(name),
  }, 'Remove this vehicle');
  const box = h('details', { class: 'vehicle-box', id: `vehicle-box-${name}`, open: fleet.length === 0 },
    summary, editor.root, name === 'A' ? null : remove);
  editor.root.addEventListener('input', () => {
    summary.querySelector('.vehicle-preset').textContent = presetLabel(editor.preset.input.value);
  });
  const entry = { name, editor, box, summary };
  fleet.push(entry);
  fleet.sort((a, b) => a.name.localeCompare(b.name));
  fleetList.replaceChildren(...fleet.map((v) => v.box));
  addVehicle.hidden = fleet.length >= MAX_VEHICLES;
  return entry;
}

function removeFromFleet(name) {
  const i = fleet.findIndex((v) => v.name === name);
  if (i <= 0) return;
  fleet.splice(i, 1);
  fleetList.replaceChildren(...fleet.map((v) => v.box));
  addVehicle.hidden = false;
  addVehicle.focus();
  compute();
}

function setFleet(list) {
  fleet.splice(0);
  fleetList.replaceChildren();
  for (const v of list.slice(0, MAX_VEHICLES)) addToFleet(v);
}

addVehicle.addEventListener('click', () => {
  const used = new Set(fleet.map((v) => v.editor.preset.input.value));
  const e = addToFleet({ preset: NEXT_PRESET.find((k) => !used.has(k)) ?? 'quarter-steel' });
  // The new vehicle open, the others folded to their line.
  for (const v of fleet) v.box.open = v === e;
  e.editor.preset.input.focus();
  compute();
});

// ---- the road and the passage --------------------------------------------

const road = new RoadEditor($('irregularities'), $('add-irregularity'), $('road-err'));

$('units').append(unitSwitch());

const passage = {
  speed: speedField('Speed v'),
  tolerance: field('Frequency tolerance', { value: '0.01', help: 'modes this close (relative) form one harmonic' }),
  bvMin: field('b/v curves: from', { unit: 's' }),
  bvMax: field('b/v curves: to', { unit: 's' }),
  bvPoints: field('b/v curves: points', { inputmode: 'numeric' }),
  spMin: speedField('Speed curves: from'),
  spMax: speedField('Speed curves: to'),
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
$('history-grid').append(h('div', { class: 'field' }, h('span', {}, historyOn, h('label', { for: 'history-on' }, ' Compute the tyre loads in time'))),
  history.duration.wrap, history.rate.wrap);

function setPassage(p) {
  road.set(p.road);
  passage.speed.set(p.speed);
  passage.bvMin.input.value = p.curves.b_over_v.min;
  passage.bvMax.input.value = p.curves.b_over_v.max;
  passage.bvPoints.input.value = p.curves.b_over_v.points;
  passage.spMin.set(p.curves.speed.min);
  passage.spMax.set(p.curves.speed.max);
  passage.spPoints.input.value = p.curves.speed.points;
}

function presetChosen(name, key) {
  // The first vehicle's preset brings its road and passage.
  if (name === 'A') setPassage(PRESETS[key]);
  compute();
}

// A speed field's value for the request: m/s, or the text as typed.
const speedOf = (f) => f.read();

// One request document (for vehicle editor ed), with its pointer map.
function buildRequest(ed) {
  const map = new FieldMap();
  map.add('', { input: null, error: null });
  const v = ed.read(map);
  if (v.error) return { error: v.error, map };
  const r = road.read(map);
  if (r.error) return { error: r.error, map };
  const body = { vehicle: v.vehicle, irregularity: r.irregularity };
  const add = (key, f, pointer, target = body, read = (x) => numberOf(x.input.value)) => {
    const val = read(f);
    map.add(pointer, f);
    if (val !== undefined) target[key] = val;
  };
  add('speed', passage.speed, '/speed', body, speedOf);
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
  add('min', passage.spMin, '/curves/speed/min', curves.speed, speedOf);
  add('max', passage.spMax, '/curves/speed/max', curves.speed, speedOf);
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
  for (const el of document.querySelectorAll('#request [data-role="error"]')) el.textContent = '';
  for (const el of document.querySelectorAll('#request [aria-invalid="true"]')) el.removeAttribute('aria-invalid');
  const box = $('problem');
  box.hidden = true;
  box.replaceChildren();
}

// Adds message to slot's error text, once: the same refusal can come
// from two routes (/coefficients and /simulate) or two vehicles.
function markError(slot, message) {
  if (slot.error) {
    const have = slot.error.textContent ? slot.error.textContent.split('; ') : [];
    if (!have.includes(message)) slot.error.textContent = [...have, message].join('; ');
  }
  slot.input?.setAttribute('aria-invalid', 'true');
}

// Shows a problem document: each item by the field its pointer names, the
// title and detail (and whatever has no field) in the alert above.
function showProblem(label, problem, map, status) {
  const box = $('problem');
  const loose = [];
  for (const item of problem?.errors ?? []) {
    const found = map?.locate(item.pointer);
    // A field that stands for a whole subtree (the matrices editor, the
    // vehicle) is told which member is at fault.
    if (found?.slot.error) markError(found.slot, found.exact ? item.message : `${item.pointer}: ${item.message}`);
    else loose.push(item);
  }
  box.append(h('p', {}, h('strong', {}, `${label}: ${problem?.title ?? `HTTP ${status}`}. `), problem?.detail ?? ''));
  if (loose.length) box.append(h('ul', {}, loose.map((i) => h('li', {}, `${i.pointer || '(document)'}: ${i.message}`))));
  box.hidden = false;
  if (status === 401) $('auth').hidden = false;
}
ctx.showProblem = showProblem;
ctx.setStatus = (text) => {
  $('status').textContent = text;
};

function focusFirstInvalid() {
  const el = document.querySelector('#request [aria-invalid="true"]');
  if (!el) return;
  el.closest('details')?.setAttribute('open', '');
  if (!el.closest('[hidden]')) el.focus();
}

// ---- computing -------------------------------------------------------------

async function compute() {
  const gen = ++state.generation;
  clearErrors();
  const runs = fleet.map((v) => ({ name: v.name, ed: v.editor }));
  for (const r of runs) {
    Object.assign(r, buildRequest(r.ed));
    if (r.error) {
      markError(r.error[0], r.error[1]);
      $('status').textContent = `Vehicle ${r.name}: ${r.error[1]}`;
      setState('error');
      focusFirstInvalid();
      document.getElementById('results').dataset.generation = String(gen);
      return;
    }
  }
  setState('busy');
  $('status').textContent = 'Computing...';
  const t0 = performance.now();
  const wantHistory = state.features.simulate && historyOn.checked;
  const [answers, sims] = await Promise.all([
    Promise.allSettled(runs.map((r) => coefficients(r.body))),
    wantHistory ? Promise.allSettled(runs.map((r) => call('/simulate', (r.simBody = simulateRequest(r.body, r.map))))) : [],
  ]);
  if (gen !== state.generation) return; // a newer request is on its way
  state.requests = Object.fromEntries(runs.map((r) => [r.name, r.body]));
  state.responses = {};
  state.simulations = {};
  let failed = false;
  answers.forEach((a, i) => {
    const r = runs[i];
    if (a.status === 'fulfilled') r.res = state.responses[r.name] = a.value;
    else {
      failed = true;
      showProblem(`Vehicle ${r.name}`, a.reason instanceof ApiError ? a.reason.problem : null, r.map, a.reason.status);
    }
  });
  sims.forEach((s, i) => {
    const r = runs[i];
    if (s.status === 'fulfilled') r.sim = state.simulations[r.name] = s.value;
    // The same refusal as the coefficients' is shown once, by theirs.
    else if (answers[i].status === 'fulfilled') {
      failed = true;
      showProblem(`Tyre loads in time of vehicle ${r.name}`, s.reason instanceof ApiError ? s.reason.problem : null, r.map, s.reason.status);
    }
  });
  if (!failed) {
    ctx.last = { runs: runs.map(({ name, body, map, res, sim, simBody }) => ({ name, body, map, res, sim: sim ?? null, simBody: simBody ?? null })) };
    drawAll();
    $('status').textContent = `${runs.length === 1 ? 'Vehicle A' : `${runs.length} vehicles`} computed in ${Math.round(performance.now() - t0)} ms: ` +
      runs.map((r) => `${r.name} ${r.res.harmonics.length} harmonics`).join(', ') + '.';
    ctx.emit('computed', ctx.last);
    ctx.share.update();
  } else {
    ctx.last = null;
    clearViews();
    $('status').textContent = 'The server refused the request: see the messages by the fields.';
    focusFirstInvalid();
  }
  document.getElementById('results').dataset.generation = String(gen);
  setState(failed ? 'error' : 'done');
}

function drawAll() {
  if (!ctx.last) return;
  const runs = ctx.last.runs;
  drawOverview($('panel-overview'), runs);
  drawLoads($('panel-loads'), runs, state.features.simulate && historyOn.checked);
  drawSpectrum($('panel-spectrum'), runs, ctx.bridge);
  drawCurves($('panel-curves'), runs);
}
ctx.on('bridge', () => {
  if (ctx.last) drawSpectrum($('panel-spectrum'), ctx.last.runs, ctx.bridge);
});
units.onChange(() => {
  drawAll();
  ctx.share.update();
});
viewOptions.onChange = () => {
  drawAll();
  ctx.share.update();
};

// ---- the scenario in the URL ------------------------------------------------

ctx.share.register('scenario', {
  get() {
    return {
      units: units.speed,
      vehicles: fleet.map((v) => {
        const preset = v.editor.preset.input.value;
        if (preset) return { preset };
        const read = v.editor.read(new FieldMap());
        return read.vehicle ? { vehicle: read.vehicle } : { preset: 'quarter-steel' };
      }),
      road: (() => {
        const r = road.read(new FieldMap());
        return r.irregularity ?? null;
      })(),
      speed: passage.speed.read(),
      tolerance: passage.tolerance.input.value,
      bv: [passage.bvMin.input.value, passage.bvMax.input.value, passage.bvPoints.input.value],
      sp: [passage.spMin.read(), passage.spMax.read(), passage.spPoints.input.value],
      history: state.features.simulate ? [historyOn.checked, history.duration.input.value, history.rate.input.value] : undefined,
      views: { ...viewOptions.state },
      tab: currentTab(),
    };
  },
  set(s) {
    if (s.units) units.set(s.units);
    if (Array.isArray(s.vehicles) && s.vehicles.length) {
      setFleet(s.vehicles.map((v) => (v.preset && PRESETS[v.preset] ? { preset: v.preset } : { vehicle: v.vehicle })));
    }
    if (s.road) road.set(Array.isArray(s.road) ? s.road : [s.road]);
    if (s.speed !== undefined) passage.speed.set(s.speed);
    if (s.tolerance !== undefined) passage.tolerance.input.value = s.tolerance;
    if (Array.isArray(s.bv)) [passage.bvMin.input.value, passage.bvMax.input.value, passage.bvPoints.input.value] = s.bv;
    if (Array.isArray(s.sp)) {
      passage.spMin.set(s.sp[0]);
      passage.spMax.set(s.sp[1]);
      passage.spPoints.input.value = s.sp[2];
    }
    if (Array.isArray(s.history)) [historyOn.checked, history.duration.input.value, history.rate.input.value] = s.history;
    if (s.views) Object.assign(viewOptions.state, s.views);
    if (s.tab) state.tab = s.tab;
  },
});
let restoring = false;

// Replaces the scenario (the state a fragment holds under "scenario") and
// computes it: the panels' example buttons use this.
ctx.loadScenario = (scenario) => {
  restoring = true;
  try {
    ctx.share.restore({ scenario });
  } finally {
    restoring = false;
  }
  return compute();
};
ctx.share.update = () => {
  if (!restoring) writeFragment(ctx.share.collect());
};

$('share').addEventListener('click', async () => {
  ctx.share.update();
  const url = window.location.href;
  try {
    await navigator.clipboard.writeText(url);
    $('share-status').textContent = 'The link is on the clipboard; it is also in the address bar.';
  } catch {
    $('share-status').textContent = 'The address bar holds the link to this scenario: copy it from there.';
  }
});

// ---- start -----------------------------------------------------------------

async function detect() {
  try {
    const spec = await call('/openapi.yaml');
    state.features = featuresOf(spec);
    $('auth').hidden = true;
  } catch (e) {
    if (e.status === 401) {
      $('auth').hidden = false;
      $('status').textContent = 'This server needs a bearer token: enter it above.';
      return false;
    }
    state.features = { simulate: false, damping: false, csv: false };
  }
  const f = state.features;
  for (const v of fleet) v.editor.setDamping(f.damping);
  $('history-fields').hidden = !f.simulate;
  document.body.dataset.simulate = String(f.simulate);
  document.body.dataset.damping = String(f.damping);
  return true;
}

$('request').addEventListener('submit', (ev) => {
  ev.preventDefault();
  compute();
});
$('compare-steel-air').addEventListener('click', () => {
  setFleet([{ preset: 'quarter-steel' }, { preset: 'quarter-air' }]);
  setPassage(PRESETS['quarter-steel']);
  compute();
});
$('auth').addEventListener('submit', async (ev) => {
  ev.preventDefault();
  setToken($('token').value.trim());
  if (await detect()) compute();
});
function showScenario(show) {
  const app = $('app');
  const hide = !show;
  app.classList.toggle('scenario-hidden', hide);
  $('request').hidden = hide;
  $('toggle-scenario').textContent = hide ? 'Show' : 'Hide';
  $('toggle-scenario').setAttribute('aria-expanded', String(!hide));
  for (const p of document.querySelectorAll('.panel:not([hidden])')) window.requestAnimationFrame(() => showTab(p.dataset.panel));
}
$('toggle-scenario').addEventListener('click', () => showScenario($('app').classList.contains('scenario-hidden')));

makeTabs($('tabs'), [
  ['overview', 'Overview', $('panel-overview')],
  ['loads', 'Loads in time', $('panel-loads')],
  ['spectrum', 'Spectrum', $('panel-spectrum')],
  ['curves', 'Curves (Figs. 6-11)', $('panel-curves')],
  ['bridge', 'Bridge', $('panel-bridge')],
  ['study', 'Study', $('panel-study')],
]);
mountBridge($('panel-bridge'));
mountStudy($('panel-study'));

async function start() {
  const saved = readFragment();
  // On a narrow screen the results come first: the scenario starts folded.
  if (window.matchMedia('(max-width: 900px)').matches) showScenario(false);
  addToFleet({ preset: 'quarter-steel' });
  setPassage(PRESETS['quarter-steel']);
  const ok = await detect();
  if (saved) {
    restoring = true;
    try {
      ctx.share.restore(saved);
    } finally {
      restoring = false;
    }
  }
  showTab(state.tab ?? 'overview');
  if (ok) await compute();
  else setState('error');
}
start();
