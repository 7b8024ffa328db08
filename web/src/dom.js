// dom: small helpers to build the form and the tables (no framework).

let uid = 0;

// A fresh id for a control, so every <label for> finds its control.
export function newId(prefix) {
  uid += 1;
  return `${prefix}-${uid}`;
}

// h('div', {class: 'x', id: 'y'}, child, 'text', ...): an element.
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'text') el.textContent = v;
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k.startsWith('on')) el.addEventListener(k.slice(2), v);
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  for (const c of children.flat(Infinity)) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

// A labelled text field with its error slot: {wrap, input, error}.
// `unit` is shown in the label; `pointer` is the JSON Pointer the value
// goes to in the request (data-pointer), used to place the API's errors.
export function field(label, { unit, value = '', help, inputmode = 'decimal', cls } = {}) {
  const id = newId('f');
  const err = h('span', { id: `${id}-err`, class: 'error', 'data-role': 'error' });
  const input = h('input', {
    id, type: 'text', inputmode, autocomplete: 'off', spellcheck: 'false',
    value, 'aria-describedby': help ? `${id}-help ${id}-err` : `${id}-err`,
  });
  const wrap = h('div', { class: `field${cls ? ` ${cls}` : ''}` },
    h('label', { for: id }, label, unit ? h('span', { class: 'unit' }, ` (${unit})`) : null),
    input,
    help ? h('span', { id: `${id}-help`, class: 'help' }, help) : null,
    err);
  return { wrap, input, error: err };
}

// A labelled <select> of [value, text] pairs.
export function select(label, options, value) {
  const id = newId('s');
  const err = h('span', { id: `${id}-err`, class: 'error', 'data-role': 'error' });
  const sel = h('select', { id, 'aria-describedby': `${id}-err` },
    options.map(([v, t]) => h('option', { value: v, selected: v === value }, t)));
  const wrap = h('div', { class: 'field' }, h('label', { for: id }, label), sel, err);
  return { wrap, input: sel, error: err };
}

// A labelled <textarea>.
export function textarea(label, { value = '', rows = 6, help } = {}) {
  const id = newId('t');
  const err = h('span', { id: `${id}-err`, class: 'error', 'data-role': 'error' });
  const ta = h('textarea', {
    id, rows, spellcheck: 'false',
    'aria-describedby': help ? `${id}-help ${id}-err` : `${id}-err`,
  });
  ta.value = value;
  const wrap = h('div', { class: 'field wide' },
    h('label', { for: id }, label),
    help ? h('span', { id: `${id}-help`, class: 'help' }, help) : null,
    ta, err);
  return { wrap, input: ta, error: err };
}

// Significant digits for read-outs and tables.
export function fmt(v, digits = 6) {
  if (v === null || v === undefined) return '--';
  if (typeof v !== 'number') return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e-3 && a < 1e7) return String(Number(v.toPrecision(digits)));
  return v.toExponential(digits - 1);
}
