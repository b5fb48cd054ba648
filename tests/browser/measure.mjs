// Figures of the viewer, not a test (timings vary with the machine): page size, time to the
// first frame, and frames drawn per second while playing with every overlay on; or, with
// --watch, the time from a save to the new page of `fcmsim sim --watch --html`.
//
//   node tests/browser/measure.mjs PAGE.html [seconds of play, default 5]
//   node tests/browser/measure.mjs --watch GRAPH.fcm WORLD.world [sim arguments...]
//
// --watch copies the graph's folder (its .fcm files) to a temporary one, runs `fcmsim sim`
// (FCMSIM to change; default target/release/fcmsim) on the copy with --watch --html, opens
// the page, then saves the copy three times (a comment appended) and prints each time from
// the write to the new page drawn. Uses Debian's chromium (CHROMIUM to change) as the browser
// test does.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { spawn } from 'node:child_process';
import { pathToFileURL, fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const launch = () => chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu'] });

if (process.argv[2] === '--watch') {
  const [graph, world, ...rest] = process.argv.slice(3);
  if (!graph || !world) { console.error('usage: node measure.mjs --watch GRAPH.fcm WORLD.world [ARGS]'); process.exit(2); }
  const root = path.join(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
  const fcmsim = process.env.FCMSIM || path.join(root, 'target/release/fcmsim');
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'fcmsim-measure-'));
  for (const f of fs.readdirSync(path.dirname(graph)).filter((f) => f.endsWith('.fcm'))) {
    fs.copyFileSync(path.join(path.dirname(graph), f), path.join(dir, f));
  }
  const copy = path.join(dir, path.basename(graph));
  const child = spawn(fcmsim, ['sim', copy, world, ...rest, '--watch', '--html', path.join(dir, 'w.html')],
    { stdio: ['ignore', 'ignore', 'pipe'] });
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  const browser = await launch();
  try {
    const t0 = Date.now();
    while (!/page at (http:\/\/127\.0\.0\.1:\d+\/)/.test(stderr) || !/waiting for a change/.test(stderr)) {
      if (Date.now() - t0 > 600000 || child.exitCode !== null) throw new Error(`no page:\n${stderr}`);
      await new Promise((r) => setTimeout(r, 50));
    }
    const url = stderr.match(/page at (http:\/\/127\.0\.0\.1:\d+\/)/)[1];
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    await page.goto(url);
    await page.waitForFunction(() => window.viewer && window.viewer.ready, null, { timeout: 120000 });
    const times = [];
    for (let i = 0; i < 3; i++) {
      const before = await page.evaluate(() => RELOAD);
      const loaded = page.waitForEvent('load', { timeout: 600000 });
      const saved = Date.now();
      fs.appendFileSync(copy, `\n# measure.mjs: save ${i + 1}\n`);
      await loaded;
      await page.waitForFunction((v) => window.viewer && window.viewer.ready && RELOAD > v, before, { timeout: 600000 });
      times.push(Date.now() - saved);
    }
    console.log(JSON.stringify({ save_to_page_ms: times, median_ms: [...times].sort((a, b) => a - b)[1] }));
  } finally {
    child.kill();
    await browser.close();
    fs.rmSync(dir, { recursive: true, force: true });
  }
  process.exit(0);
}

const [file, seconds = '5'] = process.argv.slice(2);
if (!file) { console.error('usage: node measure.mjs PAGE.html [SECONDS]'); process.exit(2); }
const browser = await launch();
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
await page.goto(pathToFileURL(file).href);
await page.waitForFunction(() => window.viewer && window.viewer.ready, null, { timeout: 120000 });
const first = await page.evaluate(() => window.viewer.firstFrameMs);
const fps = await page.evaluate(async (seconds) => {
  const v = window.viewer;
  for (const box of document.querySelectorAll('#overlays input')) v.setOverlay(box.id.slice(2), true);
  v.followRobot(0);
  v.seek(Math.floor(v.frameCount() / 3));
  document.getElementById('speed').value = '10';
  v.speed = 10;
  document.getElementById('play').click();
  const d0 = v.stats.draws, t0 = performance.now();
  await new Promise((r) => setTimeout(r, seconds * 1000));
  const frames = v.stats.draws - d0, ms = performance.now() - t0;
  document.getElementById('play').click();
  return { frames, ms };
}, Number(seconds));
console.log(JSON.stringify({
  page_kib: Math.round(fs.statSync(file).size / 1024),
  first_frame_ms: Math.round(first),
  fps_all_overlays: +(fps.frames / fps.ms * 1000).toFixed(1),
}));
await browser.close();
