// request: from the form's text to the API's request documents, and the
// map from each JSON Pointer of a request to the field it came from.

// The value of a number field: a number when the text is one, the text
// itself otherwise (the API refuses it with its own message, shown by the
// field), undefined when empty (the member is left out; the API says when
// it is required).
export function numberOf(text) {
  const t = String(text).trim();
  if (t === '') return undefined;
  if (/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(t)) {
    const v = Number(t);
    if (Number.isFinite(v)) return v;
  }
  return t;
}

// Two columns of numbers, x and elevation, one sample a line, separated
// by spaces, tabs, commas or semicolons, as pasted from a spreadsheet.
// Blank lines and lines starting with # are skipped, and so is a first
// line that is not numeric (a header).  Returns {x, elevation} or
// {error} naming the line.
export function parseProfile(text) {
  const x = [];
  const elevation = [];
  const lines = String(text).split(/\r\n|\n|\r/);
  let seenData = false;
  for (let i = 0; i < lines.length; i++) {
    const line = lines[i].trim();
    if (line === '' || line.startsWith('#')) continue;
    const cells = line.split(/[\s,;]+/).filter((c) => c !== '');
    const nums = cells.map((c) => numberOf(c));
    const numeric = nums.every((n) => typeof n === 'number');
    if (!seenData && !numeric) {
      seenData = true; // a header line
      continue;
    }
    seenData = true;
    if (cells.length !== 2 || !numeric) {
      return { error: `line ${i + 1}: expected two numbers (x and elevation, m), got "${line.slice(0, 40)}"` };
    }
    x.push(nums[0]);
    elevation.push(nums[1]);
  }
  if (x.length < 2) return { error: 'a profile needs at least two samples (one "x elevation" pair a line)' };
  return { x, elevation };
}

// Writes a profile as the two columns parseProfile reads.
export function formatProfile(x, elevation) {
  return x.map((xi, i) => `${xi}\t${elevation[i]}`).join('\n');
}

// Pointer -> error slot of the fields that produced a request.  A pointer
// the map does not hold goes to its longest registered prefix, so that
// "/vehicle/mass/0/1" finds the matrices editor registered at
// "/vehicle/mass" or "/vehicle", and "" the form's own alert.
export class FieldMap {
  constructor() {
    this.slots = new Map();
  }

  add(pointer, slot) {
    this.slots.set(pointer, slot);
  }

  // {slot, exact} for the pointer, or null.
  locate(pointer) {
    let p = pointer;
    for (;;) {
      if (this.slots.has(p)) return { slot: this.slots.get(p), exact: p === pointer };
      if (p === '') return null;
      p = p.slice(0, p.lastIndexOf('/'));
    }
  }
}

// Appends a JSON Pointer reference token (RFC 6901 escapes).
export function ptr(base, token) {
  return `${base}/${String(token).replace(/~/g, '~0').replace(/\//g, '~1')}`;
}
