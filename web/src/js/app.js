// The viewer's pages (#/ the study list, #/study/{id} one study), the click tools and the
// keyboard. Everything it shows comes from the server's public API.
import { getJson, setToken, studyPath, token } from './api.js';
import { Findings } from './findings.js';
import { ExamView, showExams } from './exam.js';
import { FlatView } from './flat-view.js';
import { LinkedViews } from './linked-views.js';
import { keepListFresh, setUpUploads, showStudies, stopFollowing } from './studies.js';

const message = document.getElementById('message');
let tool = 'inspect';

function showError(error) {
  message.textContent = error.status ? `${error.message} (HTTP ${error.status})` : error.message;
  message.hidden = false;
  console.warn('colonflat:', error.message);  // a warning, not an error: the reader saw it
}

function clearError() {
  message.hidden = true;
}

const flat = new FlatView(document.getElementById('flat-view'), document.getElementById('ruler'),
                          document.getElementById('scale'));
const views = new LinkedViews(flat, (point) => flat.mark('cursor', point, 'marker'), showError);
const findings = new Findings(flat, (point) => inspect(point), showError);
flat.onViewChange = (segment) => highlightSegment(segment);
const exam = new ExamView(showError);

// Shows one page: 'list-page', 'study-page' or 'exam-page'.
function showPage(id) {
  for (const page of ['list-page', 'study-page', 'exam-page'])
    document.getElementById(page).hidden = page !== id;
}

// A colon point { segment, u, v }: the cursor there and the linked views of it.
function inspect(point) {
  flat.mark('cursor', point, 'marker');
  views.show(point);
}

// The rectum end of a segment, half way round.
function startOf(segment) {
  const { width_mm: width, height_mm: height } = flat.frame(segment).ruler;
  return { segment, u: width / 2, v: Math.min(10, height / 2) };
}

// The reader's layout: stacked rows or one strip (kept in this browser); until chosen, the
// screen's shape chooses.
const LAYOUT_KEY = 'colonflat.layout';

function setArrangement(kind, remember) {
  if (remember) localStorage.setItem(LAYOUT_KEY, kind);
  flat.setArrangement(kind);
  showArrangement();
}

function showArrangement() {
  document.querySelectorAll('[data-layout]').forEach((b) =>
    b.classList.toggle('on', b.dataset.layout === flat.arrangement));
}

function setTool(name) {
  tool = name;
  document.querySelectorAll('[data-tool]').forEach((b) => b.classList.toggle('on', b.dataset.tool === name));
}

flat.onClick = async (point) => {
  clearError();
  if (tool === 'mark') {
    await findings.mark(point);
    inspect(point);
  } else if (tool === 'measure') {
    if (await findings.measure(point)) setTool('inspect');
  } else {
    inspect(point);
  }
};

async function openStudy(id) {
  stopFollowing();
  showPage('study-page');
  try {
    const study = await getJson(studyPath(id));
    const input = study.input || {};
    document.getElementById('study-title').textContent =
      [input.series_description || input.study_description || study.input_name,
       study.colon_length_mm ? `colon ${(study.colon_length_mm / 10).toFixed(0)} cm` : '']
        .filter(Boolean).join(' · ');
    flat.arrangement = localStorage.getItem(LAYOUT_KEY);
    await flat.open(id, study.layout || null, document.getElementById('mode').value);
    showArrangement();
    showSegments();
    await findings.load(id);
    // The linked views start at the rectum end, not empty.
    inspect(startOf([...flat.frames.keys()][0]));
  } catch (e) {
    showError(e);
  }
}

// The segment bar: every segment in order (a button for each flattened one, its stretch of the
// colon in cm, that brings its start into view) and every gap between them with its length —
// what no image shows, said so.
function showSegments() {
  const bar = document.getElementById('segments');
  bar.replaceChildren();
  const layout = flat.colon;
  if (!layout) return;
  const cm = (mm) => (mm / 10).toFixed(0);
  layout.segments.forEach((segment, k) => {
    if (k > 0) {
      const gap = layout.gaps[k - 1];
      const note = document.createElement('span');
      note.className = 'gap';
      note.textContent = gap.note;
      bar.append(note);
    }
    const button = document.createElement('button');
    button.dataset.segment = segment.id;
    button.textContent = `Segment ${segment.id} · ${cm(segment.start_mm)}–${cm(segment.end_mm)} cm`;
    button.disabled = !segment.flattened;
    if (!segment.flattened) button.title = 'not flattened: review in 2D';
    button.addEventListener('click', () => {
      clearError();
      const start = startOf(segment.id);
      flat.goTo({ ...start, v: Math.min(150, flat.frame(segment.id).ruler.height_mm / 2) }, 320);
      highlightSegment(segment.id);
      inspect(start);
    });
    bar.append(button);
  });
  highlightSegment(flat.centre()?.point.segment);
}

// Marks the segment in view on the segment bar.
function highlightSegment(id) {
  document.querySelectorAll('#segments button').forEach((b) =>
    b.classList.toggle('on', Number(b.dataset.segment) === id));
}

function openList() {
  showPage('list-page');
  document.getElementById('study-title').textContent = '';
  showStudies(showError);
  showExams(showError);
  keepListFresh(showError, () => showExams(showError));
}

async function openExam(id) {
  stopFollowing();
  showPage('exam-page');
  try {
    await exam.open(id);
  } catch (e) {
    showError(e);
  }
}

function route() {
  clearError();
  const study = location.hash.match(/^#\/study\/([0-9a-f]{16})$/);
  const examMatch = location.hash.match(/^#\/exam\/([0-9a-f]{16})$/);
  if (study) openStudy(study[1]);
  else if (examMatch) openExam(examMatch[1]);
  else openList();
}

function onKey(event) {
  if (event.target.matches('input, select, textarea') || document.getElementById('study-page').hidden)
    return;
  const keys = {
    ArrowRight: () => (event.shiftKey ? views.move('right') : flat.panBy(0.2)),
    ArrowLeft: () => (event.shiftKey ? views.move('left') : flat.panBy(-0.2)),
    ArrowUp: () => flat.panBy(0, -0.2),
    ArrowDown: () => flat.panBy(0, 0.2),
    PageDown: () => flat.page(1),
    PageUp: () => flat.page(-1),
    '+': () => flat.zoomBy(1.5),
    '=': () => flat.zoomBy(1.5),
    '-': () => flat.zoomBy(1 / 1.5),
    0: () => flat.home(),
    n: () => findings.step(1),
    p: () => findings.step(-1),
    f: () => views.move('forward'),
    b: () => views.move('back'),
    i: () => setTool('inspect'),
    m: () => setTool('mark'),
    s: () => setTool('measure'),
    l: () => setArrangement(flat.arrangement === 'rows' ? 'strip' : 'rows', true),
    Escape: () => setTool('inspect'),
  };
  const action = keys[event.key];
  if (!action) return;
  event.preventDefault();
  action();
}

const tokenInput = document.getElementById('token');
tokenInput.value = token();
tokenInput.addEventListener('change', () => {
  setToken(tokenInput.value.trim());
  route();
});
document.querySelectorAll('[data-tool]').forEach((b) => b.addEventListener('click', () => setTool(b.dataset.tool)));
document.querySelectorAll('[data-layout]').forEach((b) =>
  b.addEventListener('click', () => setArrangement(b.dataset.layout, true)));
document.getElementById('mode').addEventListener('change', (e) => flat.setMode(e.target.value));
document.getElementById('zoom-in').addEventListener('click', () => flat.zoomBy(1.5));
document.getElementById('zoom-out').addEventListener('click', () => flat.zoomBy(1 / 1.5));
document.getElementById('home').addEventListener('click', () => flat.home());
document.addEventListener('keydown', onKey);
window.addEventListener('hashchange', route);
setUpUploads(showError);
route();
