// The study list: every study with its state, a live progress bar while it is computed (the
// server's event stream), its error when it failed; and uploads by drag and drop.
import { getJson, request, streamEvents, studyPath, upload } from './api.js';

const streams = new Map();  // study id -> AbortController of its event stream

function cell(text, className) {
  const td = document.createElement('td');
  td.textContent = text;
  if (className) td.className = className;
  return td;
}

function describe(study) {
  const input = study.input || {};
  return input.series_description || input.study_description || input.modality || '';
}

function statusCell(study) {
  const td = document.createElement('td');
  td.className = `status-${study.status}`;
  td.dataset.status = study.status;
  const label = document.createElement('span');
  label.className = 'state';
  td.append(label);
  if (study.status === 'queued' || study.status === 'running') {
    const bar = document.createElement('progress');
    bar.max = 1;
    td.append(' ', bar);
  }
  if (study.status === 'failed') {
    const error = document.createElement('span');
    error.className = 'error';
    td.append(error);
  }
  updateStatus(td, study);
  return td;
}

function updateStatus(td, study) {
  const label = td.querySelector('.state');
  label.textContent = study.status === 'running' ? `${study.stage || 'running'}` : study.status;
  const bar = td.querySelector('progress');
  if (bar) bar.value = study.progress || 0;
  const error = td.querySelector('.error');
  if (error) error.textContent = study.error || 'failed';
}

function row(study, onChange) {
  const tr = document.createElement('tr');
  tr.className = study.status;
  tr.dataset.id = study.id;
  const name = document.createElement('td');
  if (study.status === 'ready') {
    const link = document.createElement('a');
    link.href = `#/study/${study.id}`;
    link.textContent = describe(study) || study.id;
    name.append(link);
  } else {
    name.textContent = describe(study) || study.id;
  }
  const created = new Date(study.created_ms).toLocaleString();
  const length = study.colon_length_mm ? `${(study.colon_length_mm / 10).toFixed(1)} cm` : '';
  const remove = document.createElement('button');
  remove.textContent = 'Delete';
  remove.title = 'Delete the study and its files';
  remove.addEventListener('click', async () => {
    if (!confirm('Delete this study and all its files?')) return;
    await request(studyPath(study.id), { method: 'DELETE' }).catch(onChange.error);
    onChange.reload();
  });
  const actions = document.createElement('td');
  actions.append(remove);
  tr.append(name, cell(study.input_name || ''), cell(created), cell(length), statusCell(study), actions);
  return tr;
}

// Follows a computing study's events; reloads the list when it is done.
function follow(study, onChange) {
  if (streams.has(study.id)) return;
  const abort = new AbortController();
  streams.set(study.id, abort);
  streamEvents(studyPath(study.id, '/events'), (name, data) => {
    // The list may have been redrawn since: update the row that is there now.
    const td = document.querySelector(`#studies tr[data-id="${study.id}"] td[data-status]`);
    if (data && td) updateStatus(td, data);
    if (name === 'ready' || name === 'failed' || name === 'cancelled') onChange.reload();
  }, abort.signal).catch(onChange.error).finally(() => streams.delete(study.id));
}

let refresh = null;

export function stopFollowing() {
  for (const abort of streams.values()) abort.abort();
  streams.clear();
  clearInterval(refresh);
  refresh = null;
}

// Studies also arrive from other readers, uploads elsewhere and PACS integrations: the list
// refreshes itself while it is shown, and so does what `also` draws beside it (the exams).
export function keepListFresh(onError, also = () => {}, seconds = 3) {
  clearInterval(refresh);
  refresh = setInterval(() => {
    showStudies(onError);
    also();
  }, seconds * 1000);
}

export async function showStudies(onError) {
  const body = document.querySelector('#studies tbody');
  const onChange = { reload: () => showStudies(onError), error: onError };
  let list;
  try {
    list = await getJson('/api/v1/studies');
  } catch (e) {
    onError(e);
    return;
  }
  body.replaceChildren();
  const studies = Array.isArray(list) ? list : list.studies || [];
  studies.sort((a, b) => b.created_ms - a.created_ms);
  for (const study of studies) {
    const tr = row(study, onChange);
    body.append(tr);
    if (study.status === 'queued' || study.status === 'running') follow(study, onChange);
  }
  document.getElementById('no-studies').hidden = studies.length > 0;
}

export function setUpUploads(onError) {
  const drop = document.getElementById('drop');
  const input = document.getElementById('file');
  const send = async (file) => {
    if (!file) return;
    drop.textContent = `Uploading ${file.name}…`;
    try {
      await upload(file);
    } catch (e) {
      onError(e);
    }
    drop.textContent = 'Drop another CT here, or click to choose a file.';
    drop.append(input);
    showStudies(onError);
  };
  input.addEventListener('change', () => send(input.files[0]));
  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => {
    e.preventDefault();
    drop.classList.remove('over');
    send(e.dataTransfer.files[0]);
  });
}
