// road-editor: the irregularities of the road: shape, depth, width and
// offset, or a profile pasted as two columns; one or several in sequence.

import { h, field, select, textarea } from './dom.js';
import { numberOf, parseProfile, formatProfile, ptr } from './request.js';

const SHAPES = [
  ['cosine', 'cosine: -(a/2)(1 - cos(2 pi x / b))'],
  ['half_sine', 'half_sine: -a sin(pi x / b)'],
  ['profile', 'profile: samples pasted as two columns'],
];

const EXAMPLE_PROFILE = formatProfile(
  [0, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9, 1.05, 1.2, 1.35, 1.5],
  [0, -0.004, -0.011, -0.017, -0.021, -0.022, -0.02, -0.015, -0.009, -0.003, 0]);

class Irregularity {
  constructor(road, values) {
    this.road = road;
    this.legend = h('legend');
    this.shape = select('Shape', SHAPES, values.shape ?? 'cosine');
    this.shape.input.addEventListener('change', () => this.showShape());
    this.depth = field('Depth a, > 0 a pothole, < 0 a bump', { unit: 'm', value: values.depth ?? '' });
    this.width = field('Width b', { unit: 'm', value: values.width ?? '' });
    this.offset = field('Offset along the road', { unit: 'm', value: values.offset ?? 0 });
    this.profile = textarea('Profile: x and elevation, one sample a line', {
      rows: 8,
      value: values.x ? formatProfile(values.x, values.elevation) : EXAMPLE_PROFILE,
      help: 'Paste two columns from a spreadsheet (spaces, tabs, commas or semicolons between them), in m; elevation is positive upward and starts and ends at 0.',
    });
    this.removeButton = h('button', { type: 'button', class: 'remove', onclick: () => road.remove(this) }, 'Remove');
    this.shaped = h('div', { class: 'grid' }, this.depth.wrap, this.width.wrap);
    this.root = h('fieldset', { class: 'irregularity' }, this.legend,
      h('div', { class: 'grid' }, this.shape.wrap, this.offset.wrap),
      this.shaped, this.profile.wrap, this.removeButton);
    this.showShape();
  }

  number(index, count) {
    this.legend.textContent = count > 1 ? `Irregularity ${index + 1} of ${count}` : 'Irregularity';
    this.removeButton.hidden = count === 1;
    this.removeButton.setAttribute('aria-label', `Remove irregularity ${index + 1}`);
  }

  showShape() {
    const profile = this.shape.input.value === 'profile';
    this.shaped.hidden = profile;
    this.profile.wrap.hidden = !profile;
  }

  read(map, base) {
    const shape = this.shape.input.value;
    const out = { shape };
    // A pointer at the whole item lands by its shape (with one item,
    // "/irregularity" stays the road's own slot).
    if (base !== '/irregularity') map.add(base, { input: this.shape.input, error: this.shape.error });
    map.add(ptr(base, 'shape'), this.shape);
    map.add(ptr(base, 'offset'), this.offset);
    const offset = numberOf(this.offset.input.value);
    if (shape === 'profile') {
      const p = parseProfile(this.profile.input.value);
      if (p.error) return { error: [this.profile, p.error] };
      out.x = p.x;
      out.elevation = p.elevation;
      map.add(ptr(base, 'x'), this.profile);
      map.add(ptr(base, 'elevation'), this.profile);
    } else {
      for (const k of ['depth', 'width']) {
        const v = numberOf(this[k].input.value);
        map.add(ptr(base, k), this[k]);
        if (v !== undefined) out[k] = v;
      }
    }
    if (offset !== undefined) out.offset = offset;
    return { irregularity: out };
  }
}

export class RoadEditor {
  constructor(container, addButton, error) {
    this.container = container;
    this.error = error;
    this.items = [];
    addButton.addEventListener('click', () => {
      this.add({ shape: 'half_sine', depth: -0.005, width: 0.5, offset: this.nextOffset() });
      this.items.at(-1).shape.input.focus();
    });
  }

  nextOffset() {
    let end = 0;
    for (const it of this.items) {
      const o = Number(it.offset.input.value) || 0;
      const w = Number(it.width.input.value) || 0;
      end = Math.max(end, o + w);
    }
    return Math.round((end + 3) * 1000) / 1000;
  }

  add(values) {
    const it = new Irregularity(this, values);
    this.items.push(it);
    this.container.append(it.root);
    this.renumber();
  }

  remove(it) {
    const i = this.items.indexOf(it);
    this.items.splice(i, 1);
    it.root.remove();
    this.renumber();
    this.items[Math.max(0, i - 1)].shape.input.focus();
  }

  renumber() {
    this.items.forEach((it, i) => it.number(i, this.items.length));
  }

  set(list) {
    this.items = [];
    this.container.replaceChildren();
    for (const v of list) this.add(v);
  }

  get single() {
    return this.items.length === 1;
  }

  // The request's "irregularity": an object for one, an array for several
  // (the API's pointers are then /irregularity/k/...).
  read(map) {
    map.add('/irregularity', { input: null, error: this.error });
    if (this.items.length === 1) {
      const r = this.items[0].read(map, '/irregularity');
      return r.error ? r : { irregularity: r.irregularity };
    }
    const list = [];
    for (let i = 0; i < this.items.length; i++) {
      const r = this.items[i].read(map, ptr('/irregularity', i));
      if (r.error) return r;
      list.push(r.irregularity);
    }
    return { irregularity: list };
  }
}
