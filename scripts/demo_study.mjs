// Part of scripts/demo.sh: asks a running `colonflat serve` to compute the phantom's study
// through the public API, shows its progress, and prints the viewer's URL when it is ready.
//   node scripts/demo_study.mjs http://127.0.0.1:8080 phantom/ct.nii.gz
const [base, input] = process.argv.slice(2);

async function call(path, init) {
  const response = await fetch(base + path, init);
  const body = await response.json();
  if (!response.ok) throw new Error(`${path}: ${body.detail || response.status}`);
  return body;
}

async function main() {
  for (let i = 0; i < 100; ++i) {  // the server is starting
    try {
      await fetch(base + '/healthz');
      break;
    } catch {
      await new Promise((done) => setTimeout(done, 100));
    }
  }
  const { studies } = await call('/api/v1/studies');
  let study = studies.find((s) => s.input_name === input.split('/').pop() && s.status !== 'failed');
  if (!study) {
    study = await call('/api/v1/studies', {
      method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ path: input }),
    });
  }
  for (;;) {
    study = await call(`/api/v1/studies/${study.id}`);
    const bar = '#'.repeat(Math.round(30 * study.progress)).padEnd(30, '.');
    process.stdout.write(`\rstudy ${study.id}: [${bar}] ${study.status} ${study.stage || ''}`.padEnd(90));
    if (study.status === 'ready' || study.status === 'failed') break;
    await new Promise((done) => setTimeout(done, 300));
  }
  process.stdout.write('\n');
  if (study.status === 'failed') throw new Error(`the study failed: ${study.error}`);
  console.log(`viewer: ${base}/#/study/${study.id}   (Ctrl-C stops the server)`);
}

main().catch((e) => {
  console.error(`demo: ${e.message}`);
  process.exit(1);
});
