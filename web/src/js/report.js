// A printable page of one study's findings: what, where along the colon, size in 3D, and the
// endoluminal view of each.
import { getJson, imageUrl, studyPath } from './api.js';

const id = location.hash.slice(1);

function row(item, index) {
  const tr = document.createElement('tr');
  const cells = [
    String(index + 1),
    item.label || 'finding',
    `${((item.colon_mm ?? item.arclength_mm) / 10).toFixed(1)} cm (segment ${item.segment ?? 1})`,
    item.size ? `${item.size.mm.toFixed(1)} mm` : '',
    item.point_lps.map((x) => x.toFixed(1)).join(', '),
  ];
  for (const text of cells) {
    const td = document.createElement('td');
    td.textContent = text;
    tr.append(td);
  }
  const view = document.createElement('td');
  const image = document.createElement('img');
  image.alt = `endoluminal view of finding ${index + 1}`;
  view.append(image);
  tr.append(view);
  imageUrl(studyPath(id, `/view3d?segment=${item.segment ?? 1}&u=${item.u}&v=${item.v}&width=320&height=320`))
    .then((url) => { image.src = url; })
    .catch(() => { image.alt = 'view unavailable'; });
  return tr;
}

function fact(name, value) {
  const dt = document.createElement('dt');
  dt.textContent = name;
  const dd = document.createElement('dd');
  dd.textContent = value;
  document.getElementById('study').append(dt, dd);
}

async function main() {
  try {
    const [study, body] = await Promise.all([getJson(studyPath(id)), getJson(studyPath(id, '/annotations'))]);
    const input = study.input || {};
    fact('Study', input.study_description || study.input_name || id);
    fact('Series', input.series_description || '');
    fact('Study UID', input.study_instance_uid || '');
    fact('Colon length', study.colon_length_mm ? `${(study.colon_length_mm / 10).toFixed(1)} cm` : '');
    fact('Findings', String(body.annotations.length));
    // The wall no flattened image shows is stated, never dropped.
    const layout = study.layout || { gaps: [], segments: [] };
    fact('Flattened', study.coverage !== undefined
      ? `${(study.coverage * 100).toFixed(0)} % of the colon in ${layout.segments.filter((x) => x.flattened).length} segment(s)`
      : '');
    for (const gap of layout.gaps) fact('Not visible', gap.note);
    fact('Printed', new Date().toLocaleString());
    const findings = [...body.annotations].sort((a, b) => (a.colon_mm ?? a.arclength_mm) - (b.colon_mm ?? b.arclength_mm));
    document.querySelector('#report tbody').append(...findings.map(row));
  } catch (e) {
    const error = document.getElementById('error');
    error.textContent = e.message;
    error.hidden = false;
  }
}

main();
