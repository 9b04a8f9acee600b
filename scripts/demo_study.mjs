// Part of scripts/demo.sh: asks a running `colonflat serve` to compute the phantom's series
// through the public API (the supine scan and the prone scan of the same patient: one exam),
// shows their progress, and prints the viewer's URLs when they are ready and registered.
//   node scripts/demo_study.mjs http://127.0.0.1:8080 supine:phantom/dicom prone:phantom-prone/dicom
const [base, ...inputs] = process.argv.slice(2);
const sleep = (ms) => new Promise((done) => setTimeout(done, ms));

async function call(path, init) {
  const response = await fetch(base + path, init);
  const body = await response.json();
  if (!response.ok) throw new Error(`${path}: ${body.detail || response.status}`);
  return body;
}

// The series of `position:path` already on the server (an earlier demo's), or a new one.
async function studyOf(input, studies) {
  const [position, path] = input.split(':');
  const known = studies.find((s) => s.status === 'ready' && s.position_name === position);
  if (known) return known;
  return call('/api/v1/studies', {
    method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ path }),
  });
}

function bar(fraction) {
  return '#'.repeat(Math.round(20 * fraction)).padEnd(20, '.');
}

async function main() {
  for (let i = 0; i < 100; ++i) {  // the server is starting
    try {
      await fetch(base + '/healthz');
      break;
    } catch {
      await sleep(100);
    }
  }
  const { studies } = await call('/api/v1/studies');
  let series = [];
  for (const input of inputs) series.push(await studyOf(input, studies));
  for (;;) {
    series = await Promise.all(series.map((s) => call(`/api/v1/studies/${s.id}`)));
    const line = series.map((s) => `${s.position_name || s.id}: [${bar(s.progress)}] ${s.status}`);
    process.stdout.write(`\r${line.join('  ')}`.padEnd(100));
    if (series.every((s) => s.status === 'ready' || s.status === 'failed')) break;
    await sleep(500);
  }
  process.stdout.write('\n');
  const failed = series.find((s) => s.status === 'failed');
  if (failed) throw new Error(`a series failed: ${failed.error?.detail || failed.error}`);
  for (const s of series) console.log(`viewer (${s.position_name || 'series'}): ${base}/#/study/${s.id}`);
  const examId = series[0].exam;
  if (series.length > 1 && examId) {
    for (;;) {
      const exam = await call(`/api/v1/exams/${examId}`);
      const r = exam.registrations[0];
      process.stdout.write(`\rregistering: [${bar(r ? r.progress : 0)}] ${r ? r.status : 'queued'}`.padEnd(60));
      if (exam.status !== 'registering') {
        process.stdout.write('\n');
        if (exam.status === 'failed') throw new Error(`the registration failed: ${r?.error?.detail}`);
        break;
      }
      await sleep(300);
    }
    console.log(`viewer (the exam, supine above prone): ${base}/#/exam/${examId}`);
  }
  console.log('(Ctrl-C stops the server)');
}

main().catch((e) => {
  console.error(`demo: ${e.message}`);
  process.exit(1);
});
