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

  // A finding at a colon point { segment, u, v }.
  async mark(point) {
    await this.add({ segment: point.segment, u: point.u, v: point.v, label: this.label() });
  }

  // First click: the start; second: the finding at the start with its size to the end, both
  // points on one segment (the size is measured between two wall points of one flattening).
  async measure(point) {
    if (!this.pending) {
      this.pending = point;
      this.flat.mark('measure-start', point, 'measure-start');
      return false;
    }
    const from = this.pending;
    this.pending = null;
    this.flat.unmark('measure-start');
    if (from.segment !== point.segment) {
      this.onError(new Error(`a size is measured within one segment: the first point lies in ` +
                             `segment ${from.segment}, the second in segment ${point.segment}`));
      return true;
    }
    await this.add({ segment: from.segment, u: from.u, v: from.v, label: this.label(),
                     size: { from: { u: from.u, v: from.v }, to: { u: point.u, v: point.v } } });
    return true;
  }

  async add(body) {
    try {
      const created = await sendJson('POST', studyPath(this.studyId, '/annotations'), body);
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

  // Shows a finding: centred in view, its linked views opened.
  select(index) {
    this.current = index;
    const item = this.items[index];
    this.render();
    this.flat.goTo(pointOf(item), 80);
    this.onSelect(pointOf(item));
  }

  // Along the whole colon, from the rectum end.
  sorted() {
    return [...this.items].sort((a, b) => where(a) - where(b));
  }

  describe(item) {
    const size = item.size && item.size.mm !== undefined ? `, ${item.size.mm.toFixed(1)} mm` : '';
    const region = item.anatomy ? `${item.anatomy.replace('_', ' ')}, ` : '';
    return `${item.label || 'finding'} — ${region}${(where(item) / 10).toFixed(1)} cm from the anal verge` +
           ` (segment ${segmentOf(item)})${size}`;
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
      this.flat.mark(`finding-${item.id}`, pointOf(item),
                     index === this.current ? 'finding current' : 'finding');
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

function pointOf(item) {
  return { segment: segmentOf(item), u: item.u, v: item.v };
}

// A finding's place along the whole colon, mm from the rectum end.
function where(item) {
  return item.colon_mm ?? item.arclength_mm ?? item.v;
}
