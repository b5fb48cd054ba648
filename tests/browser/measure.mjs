// Figures of the viewer, not a test (timings vary with the machine): page size, time to the
// first frame, and frames drawn per second while playing with every overlay on.
//
//   node tests/browser/measure.mjs PAGE.html [seconds of play, default 5]
//
// Uses Debian's chromium (CHROMIUM to change) as the browser test does.
import fs from 'node:fs';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const [file, seconds = '5'] = process.argv.slice(2);
if (!file) { console.error('usage: node measure.mjs PAGE.html [SECONDS]'); process.exit(2); }
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu'] });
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
