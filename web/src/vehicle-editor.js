// vehicle-editor: the form of one vehicle: a preset, the model, the fields
// of quarter_car and rigid_body (an axle table), the JSON editor of
// matrices and of articulated, and the damping fields when the API has them.

import { h, field, select, textarea, newId } from './dom.js';
import { numberOf, ptr } from './request.js';
import { PRESETS, MATRICES_EXAMPLE, formatMatrices } from './presets.js';

const QUARTER = [
  ['sprung_mass', 'Sprung mass', 'kg'],
  ['unsprung_mass', 'Unsprung mass', 'kg'],
  ['suspension_stiffness', 'Suspension stiffness', 'N/m'],
  ['tire_stiffness', 'Tyre stiffness', 'N/m'],
];
const DAMPERS = [
  ['suspension_damping', 'Suspension damping', 'N s/m'],
  ['tire_damping', 'Tyre damping', 'N s/m'],
];
const AXLE = [
  ['position', 'Position from the centre of mass, forward +', 'm'],
  ['unsprung_mass', 'Unsprung mass', 'kg'],
  ['suspension_stiffness', 'Suspension stiffness', 'N/m'],
  ['tire_stiffness', 'Tyre stiffness', 'N/m'],
];

export class VehicleEditor {
  // name: "A" or "B"; onPreset(key) is called after a preset is applied.
  constructor(name, { onPreset, defaultPreset }) {
    this.name = name;
    this.damping = false;
    this.axles = [];
    this.onPreset = onPreset;

    this.preset = select(`Vehicle ${name}: preset`, [
      ['', 'Custom (the fields below)'],
      ...Object.entries(PRESETS).map(([k, p]) => [k, p.label]),
    ], defaultPreset ?? '');
    this.preset.input.dataset.test = `preset-${name}`;
    this.preset.input.addEventListener('change', () => {
      if (this.preset.input.value) this.applyPreset(this.preset.input.value, true);
    });

    this.model = select('Model', [
      ['quarter_car', 'quarter_car: sprung and unsprung mass'],
      ['rigid_body', 'rigid_body: pitch-plane body on axles'],
      ['articulated', 'articulated: tractor and semitrailer on a kingpin (JSON)'],
      ['matrices', 'matrices: M, Kbar, S_v, K_int, l'],
    ], 'quarter_car');
    this.model.input.addEventListener('change', () => {
      // The JSON editor serves both; switching fills it with that model's example.
      const m = this.model.input.value;
      if (m === 'articulated' || m === 'matrices') {
        this.matrices.input.value = formatMatrices(m === 'articulated' ? PRESETS['tractor-semitrailer'].vehicle : MATRICES_EXAMPLE);
      }
      this.showModel();
    });

    this.vehicleError = h('span', { class: 'error', 'data-role': 'error', id: newId('verr') });

    this.quarter = {};
    const qGrid = h('div', { class: 'grid' });
    for (const [k, label, unit] of [...QUARTER, ...DAMPERS]) {
      const f = field(label, { unit });
      f.wrap.dataset.member = k;
      if (DAMPERS.some(([d]) => d === k)) f.wrap.classList.add('damping');
      this.quarter[k] = f;
      qGrid.append(f.wrap);
    }
    this.quarterBox = h('div', { class: 'model-fields', dataset: { model: 'quarter_car' } }, qGrid);

    this.rigid = { mass: field('Body mass', { unit: 'kg' }), pitch_inertia: field('Pitch inertia', { unit: 'kg m^2' }) };
    this.axleBody = h('tbody');
    this.axleHead = h('tr');
    this.addAxle = h('button', { type: 'button', onclick: () => { this.addAxleRow(); this.axles.at(-1).cells.position.input.focus(); } }, 'Add an axle');
    this.rigidBox = h('div', { class: 'model-fields', dataset: { model: 'rigid_body' } },
      h('div', { class: 'grid' }, this.rigid.mass.wrap, this.rigid.pitch_inertia.wrap),
      h('div', { class: 'axles-box' }, h('table', { class: 'axles' },
        h('caption', {}, `Axles of vehicle ${name}, front to back`),
        h('thead', {}, this.axleHead), this.axleBody)),
      this.addAxle);

    this.matrices = textarea('Vehicle as JSON (model "matrices" or "articulated")', {
      rows: 12,
      help: 'matrices: mass M, free_stiffness Kbar, sensor S_v, contact_stiffness K_int (rows of arrays), contact_positions l, gravity_dofs (optional). articulated: tractor and trailer {mass, pitch_inertia}, kingpin {tractor_position, trailer_position}, axles with their body.',
    });
    this.matrices.input.value = formatMatrices(MATRICES_EXAMPLE);
    this.matricesBox = h('div', { class: 'model-fields', dataset: { model: 'matrices' } }, this.matrices.wrap);

    this.method = select('Damping method', [
      ['', 'default (exact)'], ['exact', 'exact: state-space decomposition'], ['modal', 'modal: undamped modes, modal damping'],
    ], '');
    this.method.wrap.classList.add('damping');

    this.root = h('fieldset', { class: 'vehicle', id: `vehicle-${name}` },
      h('legend', {}, `Vehicle ${name}`),
      h('div', { class: 'grid' }, this.preset.wrap, this.model.wrap, this.method.wrap),
      this.vehicleError,
      this.quarterBox, this.rigidBox, this.matricesBox);
    // A value typed by hand is no longer the preset's.
    this.root.addEventListener('input', (ev) => {
      if (ev.target !== this.preset.input) this.preset.input.value = '';
    });
    this.renderAxleHead();
    this.setDamping(false);
    if (defaultPreset) this.applyPreset(defaultPreset, false);
    else this.showModel();
  }

  renderAxleHead() {
    const cols = [...AXLE, ...(this.damping ? DAMPERS : [])];
    this.axleHead.replaceChildren(h('th', { scope: 'col' }, 'Axle'),
      ...cols.map(([, label, unit]) => h('th', { scope: 'col' }, `${label} (${unit})`)),
      h('th', { scope: 'col' }, h('span', { class: 'visually-hidden' }, 'Remove')));
  }

  addAxleRow(values = {}) {
    const index = this.axles.length + 1;
    const row = { cells: {}, tr: h('tr') };
    row.tr.append(h('th', { scope: 'row', class: 'axle-no' }, String(index)));
    for (const [k, label, unit] of [...AXLE, ...DAMPERS]) {
      const f = field(`Axle ${index}: ${label}`, { unit, value: values[k] ?? '' });
      f.wrap.classList.add('in-table');
      f.wrap.querySelector('label').classList.add('visually-hidden');
      const td = h('td', { dataset: { member: k } }, f.wrap);
      if (DAMPERS.some(([d]) => d === k)) td.classList.add('damping');
      row.cells[k] = f;
      row.tr.append(td);
    }
    row.remove = h('button', {
      type: 'button', class: 'remove', 'aria-label': `Remove axle ${index} of vehicle ${this.name}`,
      onclick: () => this.removeAxle(row),
    }, 'Remove');
    row.tr.append(h('td', {}, row.remove));
    this.axles.push(row);
    this.axleBody.append(row.tr);
    this.setDamping(this.damping);
  }

  removeAxle(row) {
    const values = this.axles.filter((r) => r !== row).map((r) => Object.fromEntries(
      Object.entries(r.cells).map(([k, f]) => [k, f.input.value])));
    this.setAxles(values);
    (this.axles.at(-1)?.remove ?? this.addAxle).focus();
  }

  setAxles(list) {
    this.axles = [];
    this.axleBody.replaceChildren();
    for (const a of list) this.addAxleRow(a);
  }

  showModel() {
    const m = this.model.input.value;
    const shown = m === 'articulated' ? 'matrices' : m;
    for (const box of [this.quarterBox, this.rigidBox, this.matricesBox]) box.hidden = box.dataset.model !== shown;
  }

  // Damping fields are shown and sent only when the API takes them.
  setDamping(on) {
    this.damping = on;
    for (const el of this.root?.querySelectorAll('.damping') ?? []) el.hidden = !on;
    this.renderAxleHead();
  }

  applyPreset(key, notify) {
    const p = PRESETS[key];
    this.preset.input.value = key;
    this.setVehicle(p.vehicle);
    if (notify && this.onPreset) this.onPreset(key, this);
  }

  setVehicle(v) {
    this.model.input.value = v.model;
    if (v.model === 'quarter_car') {
      for (const [k, f] of Object.entries(this.quarter)) f.input.value = v[k] ?? '';
    } else if (v.model === 'rigid_body') {
      this.rigid.mass.input.value = v.mass ?? '';
      this.rigid.pitch_inertia.input.value = v.pitch_inertia ?? '';
      this.setAxles(v.axles ?? []);
    } else {
      this.matrices.input.value = formatMatrices(v);
    }
    this.method.input.value = v.damping_method ?? '';
    this.showModel();
  }

  // The vehicle document from the form, registering each field in map
  // under its pointer.  Returns {vehicle} or {error: [slot, message]}.
  read(map, base = '/vehicle') {
    const model = this.model.input.value;
    map.add(base, { input: null, error: this.vehicleError });
    let v;
    if (model === 'quarter_car') {
      v = { model };
      for (const [k, f] of Object.entries(this.quarter)) {
        if (!this.damping && DAMPERS.some(([d]) => d === k)) continue;
        const val = numberOf(f.input.value);
        map.add(ptr(base, k), f);
        if (val !== undefined) v[k] = val;
      }
    } else if (model === 'rigid_body') {
      v = { model };
      for (const k of ['mass', 'pitch_inertia']) {
        const val = numberOf(this.rigid[k].input.value);
        map.add(ptr(base, k), this.rigid[k]);
        if (val !== undefined) v[k] = val;
      }
      v.axles = this.axles.map((row, i) => {
        const a = {};
        const ab = ptr(ptr(base, 'axles'), i);
        map.add(ab, row.cells.position);
        for (const [k, f] of Object.entries(row.cells)) {
          if (!this.damping && DAMPERS.some(([d]) => d === k)) continue;
          const val = numberOf(f.input.value);
          map.add(ptr(ab, k), f);
          if (val !== undefined) a[k] = val;
        }
        return a;
      });
      map.add(ptr(base, 'axles'), { input: this.addAxle, error: this.vehicleError });
    } else {
      // Every pointer into the matrices lands on the editor.
      map.add(base, this.matrices);
      try {
        v = JSON.parse(this.matrices.input.value);
      } catch (e) {
        return { error: [this.matrices, `not JSON: ${e.message}`] };
      }
      if (v === null || typeof v !== 'object' || Array.isArray(v)) {
        return { error: [this.matrices, 'the editor must hold one JSON object, the vehicle'] };
      }
    }
    if (this.damping && this.method.input.value) {
      v.damping_method = this.method.input.value;
      map.add(ptr(base, 'damping_method'), this.method);
    }
    return { vehicle: v };
  }
}
