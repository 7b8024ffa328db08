// share: the scenario in the page's URL fragment, "#s=" and the scenario's
// JSON in base64url (RFC 4648 section 5), so that a link reproduces the
// page and a reload keeps it.  The fragment never reaches the server.

const PREFIX = '#s=';
const VERSION = 1;

function toBase64url(text) {
  const bytes = new TextEncoder().encode(text);
  let bin = '';
  for (const b of bytes) bin += String.fromCharCode(b);
  return btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

function fromBase64url(s) {
  const bin = atob(s.replace(/-/g, '+').replace(/_/g, '/'));
  return new TextDecoder().decode(Uint8Array.from(bin, (c) => c.charCodeAt(0)));
}

// The scenario of a fragment (state.v checked), or null when there is
// none or it does not decode (the page then starts from its defaults).
export function decodeFragment(hash) {
  if (!hash || !hash.startsWith(PREFIX)) return null;
  try {
    const state = JSON.parse(fromBase64url(hash.slice(PREFIX.length)));
    return state && typeof state === 'object' && state.v === VERSION ? state : null;
  } catch {
    return null;
  }
}

export function encodeFragment(state) {
  return PREFIX + toBase64url(JSON.stringify({ v: VERSION, ...state }));
}

export function readFragment() {
  return decodeFragment(window.location.hash);
}

// Replaces the fragment (no new history entry: the back button leaves the
// page, as before).
export function writeFragment(state) {
  const hash = encodeFragment(state);
  if (hash !== window.location.hash) window.history.replaceState(null, '', hash);
}
