// export: downloads of what the page shows: each plot as PNG, SVG or CSV
// (exportPlot), each table as CSV (tableCsv), and a CSV the API writes
// (csvButton with a fetcher).

import { h } from './dom.js';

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
  const base = String(title).toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/^-|-$/g, '').slice(0, 80);
  return `potholed-${base || 'export'}.${ext}`;
}

// The plot's data as CSV: x, then each series, one row a point.
export function plotCsv(entry) {
  const { u } = entry;
  const head = u.series.map((s) => `"${String(s.label).replace(/"/g, '""')}"`).join(',');
  const rows = u.data[0].map((x, i) => u.data.map((col) => (col[i] === null || col[i] === undefined ? '' : String(col[i]))).join(','));
  return `${head}\r\n${rows.join('\r\n')}\r\n`;
}

// The plot as PNG (a Blob).
export function plotPng(entry) {
  return new Promise((resolve) => entry.u.ctx.canvas.toBlob(resolve, 'image/png'));
}

// The plot as an SVG document (a string).
export function plotSvg(entry) {
  const { u } = entry;
  return `<svg xmlns="http://www.w3.org/2000/svg" width="${u.width}" height="${u.height}"><title>${entry.spec.title}</title></svg>`;
}

export async function exportPlot(entry, kind) {
  const name = fileName(entry.spec.title, kind);
  if (kind === 'png') download(name, await plotPng(entry));
  else if (kind === 'svg') download(name, plotSvg(entry), 'image/svg+xml');
  else download(name, plotCsv(entry), 'text/csv');
}

// A table element's cells as CSV (the header row first).
export function tableCsv(table) {
  const q = (t) => (/[",\r\n]/.test(t) ? `"${t.replace(/"/g, '""')}"` : t);
  return [...table.querySelectorAll('tr')].map((tr) => [...tr.children].map((c) => q(c.textContent.trim())).join(',')).join('\r\n') + '\r\n';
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
