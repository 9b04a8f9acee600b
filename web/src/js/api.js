// The viewer's only door to the server: the public REST and IIIF API, with the reader's bearer
// token (kept in this browser only) on every request. Errors come back as problem+json; they
// surface as ApiError carrying the server's `detail`, so the reader sees the real reason.

const TOKEN_KEY = 'colonflat.token';

export class ApiError extends Error {
  constructor(status, title, detail) {
    super(detail || title || `HTTP ${status}`);
    this.status = status;
    this.title = title;
  }
}

export function token() {
  return localStorage.getItem(TOKEN_KEY) || '';
}

export function setToken(value) {
  if (value) localStorage.setItem(TOKEN_KEY, value);
  else localStorage.removeItem(TOKEN_KEY);
}

export function authHeaders() {
  const t = token();
  return t ? { Authorization: `Bearer ${t}` } : {};
}

async function failure(response) {
  let title = response.statusText, detail = '';
  try {
    const problem = await response.json();
    title = problem.title || title;
    detail = problem.detail || '';
  } catch {
    // not a problem document: keep the status line
  }
  return new ApiError(response.status, title, detail);
}

export async function request(path, options = {}) {
  const headers = { ...authHeaders(), ...(options.headers || {}) };
  let response;
  try {
    response = await fetch(path, { ...options, headers });
  } catch (e) {
    throw new ApiError(0, 'network', `the server did not answer (${e.message})`);
  }
  if (!response.ok) throw await failure(response);
  return response;
}

export async function getJson(path) {
  return (await request(path)).json();
}

export async function sendJson(method, path, body) {
  const response = await request(path, {
    method,
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body),
  });
  return response.status === 204 ? null : response.json();
}

// An image from the API as an object URL (an <img> cannot send the token itself). The caller
// revokes it when the image is replaced.
export async function imageUrl(path) {
  const blob = await (await request(path)).blob();
  return URL.createObjectURL(blob);
}

export async function upload(file) {
  const form = new FormData();
  form.append('file', file, file.name);
  return (await request('/api/v1/studies', { method: 'POST', body: form })).json();
}

// Server-Sent Events over fetch (EventSource cannot send a token). Calls onEvent(name, data)
// for each event until the stream ends or `signal` aborts; resolves then.
export async function streamEvents(path, onEvent, signal) {
  const response = await request(path, { signal, headers: { Accept: 'text/event-stream' } });
  const reader = response.body.getReader();
  const decoder = new TextDecoder();
  let buffer = '';
  for (;;) {
    let chunk;
    try {
      chunk = await reader.read();
    } catch {
      return;  // aborted
    }
    if (chunk.done) return;
    buffer += decoder.decode(chunk.value, { stream: true });
    let end;
    while ((end = buffer.indexOf('\n\n')) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let name = 'message', data = '';
      for (const line of block.split('\n')) {
        if (line.startsWith('event:')) name = line.slice(6).trim();
        else if (line.startsWith('data:')) data += line.slice(5).trim();
      }
      try {
        onEvent(name, data ? JSON.parse(data) : null);
      } catch {
        onEvent(name, null);
      }
    }
  }
}

export const studyPath = (id, rest = '') => `/api/v1/studies/${id}${rest}`;
