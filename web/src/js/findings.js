// The reader's findings, kept on the server: a polyp marked with a click, its size measured with
// two clicks (the server measures between the two wall points in 3D mm — the flattened image's
// scale varies, so a distance on it would be wrong), labelled, listed, jumped to, exported.
import { getJson, request, sendJson, studyPath } from './api.js';

export class Findings {
  constructor(flat, onSelect, onError) {
    this.flat = flat;
    this.onSelect = onSelect;
    this.onError = onError;
    this.items = [];
    this.current = -1;
    this.pending = null;  // the first point of a measurement
    this.onSegment = () => {};  // told when selecting a finding opened another segment
    this.list = document.getElementById('findings');
    document.getElementById('export').addEventListener('click', () => this.exportJson());
  }

  async load(studyId) {
    this.studyId = studyId;
    this.pending = null;
    for (const item of this.items) this.flat.unmark(`finding-${item.id}`);
    this.items = [];
    document.getElementById('report').href = `report.html#${studyId}`;
    try {
      const body = await getJson(studyPath(studyId, '/annotations'));
      this.items = body.annotations;
    } catch (e) {
      this.onError(e);
    }
    this.render();
  }

  label() {
    return document.getElementById('label').value.trim() || 'finding';
  }

  async mark(uv) {
    await this.add({ u: uv.u, v: uv.v, label: this.label() });
  }

  // First click: the start; second: the finding at the start with its size to the end.
  async measure(uv) {
    if (!this.pending) {
      this.pending = uv;
      this.flat.mark('measure-start', uv.u, uv.v, 'measure-start');
      return false;
    }
    const from = this.pending;
    this.pending = null;
    this.flat.unmark('measure-start');
    await this.add({ u: from.u, v: from.v, label: this.label(),
                     size: { from: { u: from.u, v: from.v }, to: { u: uv.u, v: uv.v } } });
    return true;
  }

  async add(body) {
    try {
      const created = await sendJson('POST', studyPath(this.studyId, '/annotations'),
                                     { ...body, segment: this.flat.segment });
      this.items.push(created);
      this.current = this.items.length - 1;
      this.render();
    } catch (e) {
      this.onError(e);
    }
  }

  async remove(item) {
    try {
      await request(studyPath(this.studyId, `/annotations/${item.id}`), { method: 'DELETE' });
      this.flat.unmark(`finding-${item.id}`);
      this.items = this.items.filter((x) => x.id !== item.id);
      this.current = Math.min(this.current, this.items.length - 1);
      this.render();
    } catch (e) {
      this.onError(e);
    }
  }

  // Steps to the next (+1) or previous (−1) finding along the colon and shows it.
  step(direction) {
    if (!this.items.length) return;
    const order = this.sorted();
    const at = order.indexOf(this.items[this.current]);
    const next = order[(at + direction + order.length) % order.length];
    this.select(this.items.indexOf(next));
  }

  // Shows a finding, opening its segment first when another one is shown.
  async select(index) {
    this.current = index;
    const item = this.items[index];
    if (segmentOf(item) !== this.flat.segment) {
      await this.flat.open(this.studyId, undefined, segmentOf(item));
      this.onSegment(segmentOf(item));
    }
    this.render();
    this.flat.goTo(item.u, item.v, 80);
    this.onSelect(item);
  }

  // Along the whole colon, from the rectum end.
  sorted() {
    return [...this.items].sort((a, b) => where(a) - where(b));
  }

  describe(item) {
    const size = item.size && item.size.mm !== undefined ? `, ${item.size.mm.toFixed(1)} mm` : '';
    return `${item.label || 'finding'} — segment ${segmentOf(item)}, ${(where(item) / 10).toFixed(1)} cm${size}`;
  }

  render() {
    this.list.replaceChildren();
    for (const item of this.sorted()) {
      const index = this.items.indexOf(item);
      const li = document.createElement('li');
      li.dataset.id = item.id;
      li.textContent = this.describe(item);
      li.classList.toggle('current', index === this.current);
      li.addEventListener('click', () => this.select(index));
      const remove = document.createElement('button');
      remove.textContent = '×';
      remove.title = 'Delete this finding';
      remove.addEventListener('click', (e) => {
        e.stopPropagation();
        this.remove(item);
      });
      li.append(remove);
      this.list.append(li);
      // The image shows one segment: only its findings are marked on it.
      if (segmentOf(item) === this.flat.segment)
        this.flat.mark(`finding-${item.id}`, item.u, item.v,
                       index === this.current ? 'finding current' : 'finding');
      else this.flat.unmark(`finding-${item.id}`);
    }
  }

  exportJson() {
    const body = { study: this.studyId, exported: new Date().toISOString(),
                   frame: 'DICOM patient coordinates (LPS), mm', findings: this.sorted() };
    const link = document.createElement('a');
    link.href = URL.createObjectURL(new Blob([JSON.stringify(body, null, 2)],
                                             { type: 'application/json' }));
    link.download = `findings-${this.studyId}.json`;
    link.click();
    setTimeout(() => URL.revokeObjectURL(link.href), 1000);
  }
}

// A finding's segment (findings from before segments were stored lie on the first).
function segmentOf(item) {
  return item.segment ?? 1;
}

// A finding's place along the whole colon, mm from the rectum end.
function where(item) {
  return item.colon_mm ?? item.arclength_mm ?? item.v;
}
