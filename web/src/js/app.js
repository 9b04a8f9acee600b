// The viewer's pages (#/ the study list, #/study/{id} one study), the click tools and the
// keyboard. Everything it shows comes from the server's public API.
import { getJson, setToken, studyPath, token } from './api.js';
import { Findings } from './findings.js';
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
const views = new LinkedViews(flat, (u, v) => flat.mark('cursor', u, v, 'marker'), showError);
const findings = new Findings(flat, (item) => inspect(item), showError);
findings.onSegment = () => showSegments();

function inspect({ u, v }) {
  flat.mark('cursor', u, v, 'marker');
  views.show(u, v);
}

function setTool(name) {
  tool = name;
  document.querySelectorAll('[data-tool]').forEach((b) => b.classList.toggle('on', b.dataset.tool === name));
}

flat.onClick = async (uv, event) => {
  clearError();
  if (tool === 'mark') {
    await findings.mark(uv);
    inspect(uv);
  } else if (tool === 'measure') {
    if (await findings.measure(uv)) setTool('inspect');
  } else {
    inspect(uv);
  }
};

async function openStudy(id) {
  stopFollowing();
  document.getElementById('list-page').hidden = true;
  document.getElementById('study-page').hidden = false;
  try {
    const study = await getJson(studyPath(id));
    const input = study.input || {};
    document.getElementById('study-title').textContent =
      [input.series_description || input.study_description || study.input_name,
       study.colon_length_mm ? `colon ${(study.colon_length_mm / 10).toFixed(0)} cm` : '']
        .filter(Boolean).join(' · ');
    flat.layout = study.layout || null;
    const first = flat.layout ? flat.layout.segments.find((s) => s.flattened) : null;
    await flat.open(id, document.getElementById('mode').value, first ? first.id : 1);
    showSegments();
    await findings.load(id);
    // The linked views start at the rectum end, not empty.
    inspect({ u: flat.ruler.width_mm / 2, v: Math.min(10, flat.ruler.height_mm / 2) });
  } catch (e) {
    showError(e);
  }
}

// The segment bar: every segment in order (a button for each flattened one, its stretch of the
// colon in cm) and every gap between them with its length — what no image shows, said so.
function showSegments() {
  const bar = document.getElementById('segments');
  bar.replaceChildren();
  const layout = flat.layout;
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
    button.classList.toggle('on', segment.id === flat.segment);
    button.addEventListener('click', async () => {
      clearError();
      try {
        await flat.open(flat.studyId, undefined, segment.id);
        showSegments();
        findings.render();
        inspect({ u: flat.ruler.width_mm / 2, v: Math.min(10, flat.ruler.height_mm / 2) });
      } catch (e) {
        showError(e);
      }
    });
    bar.append(button);
  });
}

function openList() {
  document.getElementById('study-page').hidden = true;
  document.getElementById('list-page').hidden = false;
  document.getElementById('study-title').textContent = '';
  showStudies(showError);
  keepListFresh(showError);
}

function route() {
  clearError();
  const match = location.hash.match(/^#\/study\/([0-9a-f]{16})$/);
  if (match) openStudy(match[1]);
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
    PageDown: () => flat.panBy(0.9),
    PageUp: () => flat.panBy(-0.9),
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
document.getElementById('mode').addEventListener('change', (e) => flat.setMode(e.target.value));
document.getElementById('zoom-in').addEventListener('click', () => flat.zoomBy(1.5));
document.getElementById('zoom-out').addEventListener('click', () => flat.zoomBy(1 / 1.5));
document.getElementById('home').addEventListener('click', () => flat.home());
document.addEventListener('keydown', onKey);
window.addEventListener('hashchange', route);
setUpUploads(showError);
route();
