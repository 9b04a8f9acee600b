// A printable page of one study's findings report (GET /api/v1/studies/{id}/report: the same
// typed report the export writes as DICOM SR and SC page): per finding where, how large, its
// C-RADS category, the reader's comment, whether it was seen in the exam's other position (supine
// and prone) and its key images; the exam's category; the colon no flattened image shows.
import { getJson, imageUrl, studyPath } from './api.js';

const id = location.hash.slice(1);

function element(tag, text, className) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = text;
  if (className) e.className = className;
  return e;
}

function keyImage(path, alt) {
  const image = element('img');
  image.alt = alt;
  imageUrl(path)
    .then((url) => { image.src = url; })
    .catch(() => { image.alt = `${alt}: unavailable`; });
  return image;
}

// The flattened crop with a ring where the finding is (as the DICOM key image has it).
function markedKeyImage(path, mark, alt) {
  const frame = element('span', undefined, 'marked');
  frame.append(keyImage(path, alt));
  if (mark) {
    const ring = element('span', undefined, 'mark');
    ring.style.left = `${(100 * mark.x).toFixed(2)}%`;
    ring.style.top = `${(100 * mark.y).toFixed(2)}%`;
    frame.append(ring);
  }
  return frame;
}

function findingCell(item) {
  const td = element('td');
  td.append(element('div', item.label || 'finding', 'label'));
  if (item.mass) td.append(element('div', 'declared a mass'));
  if (item.comment) td.append(element('div', item.comment, 'comment'));
  // The reader's verdict in the other position, in the report's words; none when not compared.
  if (item.positions) td.append(element('div', item.positions, 'positions'));
  if (item.author) td.append(element('div', `by ${item.author}`, 'author'));
  return td;
}

function locationCell(item) {
  const td = element('td');
  if (item.anatomy_name || item.anatomy) td.append(element('div', item.anatomy_name || item.anatomy));
  td.append(element('div', `${(item.from_anal_verge_mm / 10).toFixed(1)} cm from the anal verge`));
  td.append(element('div', `segment ${item.segment}`, 'author'));
  return td;
}

function row(item) {
  const tr = element('tr');
  tr.append(element('td', String(item.number)), findingCell(item), locationCell(item));
  tr.append(element('td', item.size_mm === null ? 'not measured' : `${item.size_mm.toFixed(1)} mm`));
  tr.append(element('td', item.c_rads ? item.c_rads.category : 'none (unmeasured)'));
  const images = element('td', undefined, 'key-images');
  if (item.key_images) {
    images.append(markedKeyImage(item.key_images.flat, item.key_images.flat_mark,
                                 `flattened wall around finding ${item.number}`));
    images.append(keyImage(item.key_images.endoluminal, `endoluminal view of finding ${item.number}`));
  }
  tr.append(images);
  return tr;
}

function fact(name, value) {
  document.getElementById('study').append(element('dt', name), element('dd', value));
}

function showExam(report) {
  const exam = report.exam;
  document.getElementById('exam-category').textContent = exam.category;
  document.getElementById('exam-meaning').textContent = exam.meaning;
  const notes = document.getElementById('exam-notes');
  if (exam.inadequate) {
    notes.append(element('li', `The flattened images show ${(report.coverage * 100).toFixed(0)} % of the colon, `
      + `under the ${(exam.adequate_coverage * 100).toFixed(0)} % an adequate exam needs `
      + `(the findings alone: ${exam.findings_category}).`));
  }
  if (exam.unmeasured_findings > 0) {
    notes.append(element('li', `${exam.unmeasured_findings} finding(s) not measured and not categorised: `
      + 'measure them before relying on the category.'));
  }
}

// The wall no flattened image shows is stated, never dropped.
function showNotShown(report) {
  const list = document.getElementById('gaps');
  for (const gap of report.gaps) {
    list.append(element('li', `Collapsed between segments ${gap.after_segment} and ${gap.before_segment}, `
      + `from ${(gap.start_mm / 10).toFixed(1)} cm: ${gap.length_mm.toFixed(0)} mm not visible, review in 2D`));
  }
  for (const s of report.unflattened) {
    list.append(element('li', `Segment ${s.segment} (${s.length_mm.toFixed(0)} mm, from `
      + `${(s.start_mm / 10).toFixed(1)} cm) could not be flattened: review in 2D`));
  }
  if (!report.gaps.length && !report.unflattened.length) list.append(element('li', 'None: the whole colon is flattened.'));
}

async function main() {
  try {
    const [study, report] = await Promise.all([getJson(studyPath(id)), getJson(studyPath(id, '/report'))]);
    const input = study.input || {};
    fact('Study', input.study_description || study.input_name || id);
    fact('Series', input.series_description || '');
    fact('Study UID', input.study_instance_uid || '');
    fact('Colon length', `${(report.colon_length_mm / 10).toFixed(1)} cm, ${(report.coverage * 100).toFixed(0)} % flattened`);
    fact('Findings', String(report.findings.length));
    fact('Printed', new Date().toLocaleString());
    showExam(report);
    const tbody = document.querySelector('#report tbody');
    if (report.findings.length) tbody.append(...report.findings.map(row));
    else {
      const none = element('tr');
      none.append(Object.assign(element('td', 'No findings were marked.'), { colSpan: 6 }));
      tbody.append(none);
    }
    showNotShown(report);
  } catch (e) {
    const error = document.getElementById('error');
    error.textContent = e.message;
    error.hidden = false;
  }
}

main();
