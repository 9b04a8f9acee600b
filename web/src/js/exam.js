// Exams: the list of exams (the series of one CT colonography, with their registration's state)
// and the exam page, two series' flattened colons one above the other. A click on either puts
// the cursor there and, on the other, the region where the same wall lies (the server's
// correspond: a circle of its uncertainty radius); a finding marked on one is saved on that
// series and its predicted region stays shown on the other, where the reader confirms it ("Seen
// here") or rejects it ("Not seen"): the annotation's other_position, which the report states.
import { getJson, imageUrl, sendJson, studyPath } from './api.js';
import { FlatView } from './flat-view.js';

const examPath = (id, rest = '') => `/api/v1/exams/${id}${rest}`;
const cm = (mm) => (mm / 10).toFixed(1);

function seriesName(series) {
  return series.position_name || series.position || series.series_description || series.id;
}

// The report's words for annotation `a`'s verdict, as core/study/findings_report's
// finding_positions_text puts them (the postures the server stored with it).
function verdictText(a) {
  const here = a.position || 'this series', there = a.other_position.position || 'the other series';
  return a.other_position.seen ? `seen on ${here} and ${there}` : `${here} only: not seen ${there}`;
}

// The class of a mark that shows a verdict: `base` plus seen or not-seen.
function verdictClass(base, annotation) {
  const verdict = annotation.other_position;
  return verdict ? `${base} ${verdict.seen ? 'seen' : 'not-seen'}` : base;
}

// What a PUT of annotation `a` sends to keep it as it is: the fields the server reads, not those
// it derives (the wall point, colon_mm, the postures).
function annotationBody(a) {
  const body = { segment: a.segment, u: a.u, v: a.v, label: a.label, author: a.author,
                 comment: a.comment, mass: a.mass };
  if (a.size) body.size = { from: a.size.from, to: a.size.to };
  return body;
}

function registrationText(exam) {
  const r = exam.registrations[0];
  if (!r) return 'one series: nothing to register';
  if (r.status === 'done') return `registered · ${r.steps.map((s) => `${s.name} ${s.residual_mm.toFixed(1)} mm`).join(' · ')}`;
  if (r.status === 'failed') return `registration failed: ${r.error?.detail || ''}`;
  return `registering: ${r.stage || r.status} ${Math.round(100 * (r.progress || 0))} %`;
}

// The exams on the list page, each with its series' positions and a link when it has two.
export async function showExams(onError) {
  const body = document.querySelector('#exams tbody');
  try {
    const { exams } = await getJson('/api/v1/exams');
    body.replaceChildren(...exams.map((exam) => {
      const tr = document.createElement('tr');
      tr.dataset.id = exam.id;
      const name = document.createElement('td');
      const label = exam.series.map(seriesName).join(' + ');
      if (exam.series.length >= 2) {
        const link = document.createElement('a');
        link.href = `#/exam/${exam.id}`;
        link.textContent = label;
        name.append(link);
      } else {
        name.textContent = label;
      }
      const state = document.createElement('td');
      state.textContent = registrationText(exam);
      tr.append(name, state);
      return tr;
    }));
    document.getElementById('no-exams').hidden = exams.length > 0;
  } catch (e) {
    onError(e);
  }
}

// Mark `key` of a view drawn again with another class (its place and radius kept).
function restyle(view, key, className) {
  const mark = view.marks.get(key);
  if (mark) view.mark(key, mark.point, className, mark.radiusMm);
}

export class ExamView {
  constructor(onError) {
    this.onError = onError;
    this.tool = 'inspect';
    this.views = [0, 1].map((k) => {
      const view = new FlatView(document.getElementById(`exam-view-${k}`),
                                document.getElementById(`exam-ruler-${k}`),
                                document.getElementById(`exam-scale-${k}`));
      view.onClick = (point) => this.clicked(k, point).catch(onError);
      return view;
    });
    document.querySelectorAll('[data-exam-tool]').forEach((b) =>
      b.addEventListener('click', () => this.setTool(b.dataset.examTool)));
    this.status = document.getElementById('exam-status');
    this.view3dGeneration = [0, 0];
    this.findings = new Map();  // annotation id -> { k: the series it is on, annotation }
    this.verdictBar = document.getElementById('exam-verdict');
    this.verdictChoice = document.getElementById('exam-finding');
    this.verdictChoice.addEventListener('change', () => this.select(this.verdictChoice.value));
    document.getElementById('exam-seen').addEventListener('click', () =>
      this.judge(true).catch(onError));
    document.getElementById('exam-not-seen').addEventListener('click', () =>
      this.judge(false).catch(onError));
  }

  setTool(name) {
    this.tool = name;
    document.querySelectorAll('[data-exam-tool]').forEach((b) =>
      b.classList.toggle('on', b.dataset.examTool === name));
  }

  // Opens the exam's first two series (oldest first: the pair the server registered).
  async open(examId) {
    this.exam = await getJson(examPath(examId));
    if (this.exam.series.length < 2) throw new Error('this exam has one series: nothing to compare');
    this.series = this.exam.series.slice(0, 2);
    this.status.textContent = registrationText(this.exam);
    await Promise.all(this.series.map(async (series, k) => {
      const study = await getJson(studyPath(series.id));
      document.getElementById(`exam-name-${k}`).textContent = seriesName(series);
      for (const key of [...this.views[k].marks.keys()]) this.views[k].unmark(key);
      await this.views[k].open(series.id, study.layout || null);
    }));
    document.getElementById('study-title').textContent =
      `exam · ${this.series.map(seriesName).join(' / ')}`;
    this.findings.clear();
    this.verdictChoice.replaceChildren();
    this.verdictBar.hidden = true;
    await Promise.all(this.series.map((series, k) => this.showFindings(k)));
  }

  // The findings already on series k, each with its predicted region on the other.
  async showFindings(k) {
    const { annotations } = await getJson(studyPath(this.series[k].id, '/annotations'));
    for (const a of annotations) await this.addFinding(k, a).catch(this.onError);
  }

  // Finding `a` of series k: its mark, its predicted region on the other series, and a place in
  // the verdict bar's choice, where it becomes the finding the buttons judge.
  async addFinding(k, a) {
    this.findings.set(a.id, { k, annotation: a });
    this.views[k].mark(`finding-${a.id}`, { segment: a.segment, u: a.u, v: a.v },
                       verdictClass('finding', a));
    const option = document.createElement('option');
    option.value = a.id;
    option.textContent = `${a.label || 'finding'} (${seriesName(this.series[k])})`;
    this.verdictChoice.append(option);
    this.select(a.id);
    await this.predict(k, { segment: a.segment, u: a.u, v: a.v }, `predicted-${a.id}`);
  }

  select(id) {
    this.current = id;
    this.verdictChoice.value = id;
    this.verdictBar.hidden = false;
  }

  // The reader's verdict on the current finding where the other series shows its predicted
  // region: saved as the annotation's other_position (PUT keeps every other field as it was).
  async judge(seen) {
    const finding = this.findings.get(this.current);
    if (!finding) return;
    const { k, annotation } = finding;
    const other = this.series[1 - k];
    const body = { ...annotationBody(annotation), other_position: { series: other.id, seen } };
    const saved = await sendJson('PUT', studyPath(this.series[k].id, `/annotations/${annotation.id}`),
                                 body);
    finding.annotation = saved;
    restyle(this.views[k], `finding-${saved.id}`, verdictClass('finding', saved));
    restyle(this.views[1 - k], `predicted-${saved.id}`, verdictClass('predicted', saved));
    this.status.textContent = `${saved.label || 'finding'}: ${verdictText(saved)}`;
  }

  async clicked(k, point) {
    if (this.tool === 'mark') {
      const label = document.getElementById('exam-label').value.trim() || 'finding';
      const a = await sendJson('POST', studyPath(this.series[k].id, '/annotations'),
                               { ...point, label });
      await this.addFinding(k, a);
      return;
    }
    this.views[k].mark('cursor', point, 'marker');
    this.views[1 - k].unmark('cursor');
    await Promise.all([this.show3d(k, point), this.predict(k, point, 'cursor')]);
  }

  // Series k's endoluminal view looking at its wall point `point` (the linked 3D view); the
  // newest request wins when clicks come faster than the renders.
  async show3d(k, point) {
    const generation = ++this.view3dGeneration[k];
    const query = this.views[k].pointQuery(point);
    const url = await imageUrl(studyPath(this.series[k].id, `/view3d${query}&width=256&height=256`));
    const image = document.getElementById(`exam-3d-${k}`);
    if (generation !== this.view3dGeneration[k]) return URL.revokeObjectURL(url);
    if (image.src.startsWith('blob:')) URL.revokeObjectURL(image.src);
    image.src = url;
    image.hidden = false;
  }

  // Where series k's point lies on the other series: a region of the uncertainty radius (wall mm
  // turned into the other image's mm by its local scale), brought into view, and said in words.
  async predict(k, point, key) {
    const other = 1 - k, view = this.views[other];
    const q = await getJson(examPath(this.exam.id, `/correspond?from=${this.series[k].id}` +
      `&segment=${point.segment}&u=${point.u.toFixed(3)}&v=${point.v.toFixed(3)}`));
    const name = seriesName(this.series[other]);
    if (!q.visible) {
      view.unmark(key);
      this.status.textContent = `${name}: ${cm(q.colon_mm)} cm from the anal end, in a stretch ` +
                                'its images do not show (collapsed) — review in 2D';
      return;
    }
    const target = { segment: q.segment, u: q.u, v: q.v };
    const finding = this.findings.get(key.replace(/^predicted-/, ''));
    view.mark(key, target, key === 'cursor' ? 'predicted cursor'
                                            : verdictClass('predicted', finding?.annotation || {}),
              q.uncertainty_mm / view.wallScaleAt(target));
    view.goTo(target);
    this.status.textContent = `${name}: ${cm(q.colon_mm)} cm from the anal end, within ` +
                              `${q.uncertainty_mm.toFixed(1)} mm`;
    if (key === 'cursor') await this.show3d(other, target);  // the 3D view flies there too
  }
}
