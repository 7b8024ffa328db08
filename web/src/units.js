// units: the speed unit of the page (m/s or km/h).  Every request goes to
// the API in m/s; a speed field keeps the value it stands for in m/s
// (input.dataset.si) and shows it in the page's unit, so switching units
// back and forth never rounds a value the user typed.

import { h, field, fmt, newId } from './dom.js';
import { numberOf } from './request.js';

const FACTOR = { 'm/s': 1, 'km/h': 3.6 };
const listeners = [];
const fields = [];
let unit = 'm/s';

export const units = {
  get speed() {
    return unit;
  },
  // A speed in m/s, in the page's unit (for axes and read-outs).
  show(mps) {
    return mps === null || mps === undefined ? mps : mps * FACTOR[unit];
  },
  // An array of speeds in m/s, in the page's unit.
  showAll(a) {
    return unit === 'm/s' ? a.slice() : a.map((v) => (v === null ? null : v * FACTOR[unit]));
  },
  // The axis label of a speed: "v (km/h)".
  label(name = 'v') {
    return `${name} (${unit})`;
  },
  onChange(fn) {
    listeners.push(fn);
  },
  set(u) {
    if (!FACTOR[u] || u === unit) return;
    unit = u;
    for (const f of fields) f.redisplay();
    for (const r of document.querySelectorAll('input[name="speed-unit"]')) r.checked = r.value === u;
    for (const fn of listeners) fn(u);
  },
};

// Text for a number of m/s shown in unit u: as typed when it was typed in
// u, else converted with 10 significant digits (72 km/h is 20 m/s).
function display(si, u) {
  return String(Number((si * FACTOR[u]).toPrecision(10)));
}

// A speed field: like dom.field, with the unit in its label following the
// page's.  read() gives the value in m/s (a number), the text itself when
// it is not a number (the API says why), or undefined when empty;
// set(mps) writes a value in m/s.
export function speedField(label, opts = {}) {
  const f = field(label, { ...opts, unit: unit });
  const unitSpan = f.wrap.querySelector('.unit');
  f.typedIn = unit;
  f.input.addEventListener('input', () => {
    const v = numberOf(f.input.value);
    f.typedIn = unit;
    if (typeof v === 'number') f.input.dataset.si = String(v / FACTOR[unit]);
    else delete f.input.dataset.si;
  });
  f.set = (mps) => {
    if (mps === undefined || mps === null || mps === '') {
      f.input.value = '';
      delete f.input.dataset.si;
      return;
    }
    f.input.dataset.si = String(mps);
    f.input.value = display(mps, unit);
    f.typedIn = null;
  };
  f.read = () => {
    const v = numberOf(f.input.value);
    if (typeof v !== 'number') return v;
    // Unchanged since it was set or converted: the exact value in m/s.
    if (f.input.dataset.si !== undefined && display(Number(f.input.dataset.si), unit) === f.input.value.trim()) {
      return Number(f.input.dataset.si);
    }
    return v / FACTOR[unit];
  };
  f.redisplay = () => {
    if (unitSpan) unitSpan.textContent = ` (${unit})`;
    const v = numberOf(f.input.value);
    if (typeof v === 'number' && f.input.dataset.si !== undefined) f.input.value = display(Number(f.input.dataset.si), unit);
  };
  fields.push(f);
  return f;
}

// The m/s | km/h switch, two radio buttons.
export function unitSwitch() {
  const name = 'speed-unit';
  return h('div', { class: 'switch' }, ['m/s', 'km/h'].map((u) => {
    const id = newId('unit');
    const r = h('input', { type: 'radio', name, id, value: u, checked: u === unit });
    r.addEventListener('change', () => {
      if (r.checked) units.set(u);
    });
    return h('span', { class: 'toggle' }, r, h('label', { for: id }, u));
  }));
}

export { fmt };
