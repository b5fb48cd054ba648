// The replay viewer in a real headless browser: Debian's chromium driven by playwright-core
// (which downloads nothing). Run by `./test` after `cargo test` has built target/debug/fcmsim.
//
// FCMSIM: the binary (default ../../target/debug/fcmsim); SCREENSHOT: where the viewer's
// screenshot goes (default ../../target/viewer.png).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '../..');
const fcmsim = process.env.FCMSIM || path.join(root, 'target/debug/fcmsim');
const screenshot = process.env.SCREENSHOT || path.join(root, 'target/viewer.png');
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'fcmsim-browser-'));

let browser;
before(async () => {
  // A fresh profile each run (playwright passes it as --user-data-dir).
  browser = await chromium.launchPersistentContext(fs.mkdtempSync(path.join(tmp, 'profile-')), {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    viewport: { width: 1280, height: 800 },
  });
});
after(async () => {
  await browser?.close();
  fs.rmSync(tmp, { recursive: true, force: true });
});

function run(args) {
  const r = spawnSync(fcmsim, args, { cwd: root, encoding: 'utf8' });
  assert.equal(r.status, 0, `fcmsim ${args.join(' ')}\n${r.stdout}\n${r.stderr}`);
  return r;
}

// A page that records every console error and uncaught exception.
async function open(url) {
  const page = await browser.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  // Nothing may come from a network: only the page itself (and, with --watch, localhost).
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  await page.goto(url);
  await page.waitForFunction(() => window.viewer && window.viewer.ready, null, { timeout: 20000 });
  return { page, errors, requests };
}

// RFC 4180 CSV (the text columns are quoted when they hold commas or quotes).
function readCsv(file) {
  const text = fs.readFileSync(file, 'utf8');
  const records = [];
  let field = '', record = [], quoted = false;
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (quoted) {
      if (c === '"' && text[i + 1] === '"') { field += '"'; i++; }
      else if (c === '"') quoted = false;
      else field += c;
    } else if (c === '"') quoted = true;
    else if (c === ',') { record.push(field); field = ''; }
    else if (c === '\n') { record.push(field); records.push(record); record = []; field = ''; }
    else if (c !== '\r') field += c;
  }
  if (field || record.length) { record.push(field); records.push(record); }
  const [cols, ...rows] = records;
  return rows.map((r) => Object.fromEntries(r.map((v, i) => [cols[i], v])));
}

test('the replay page plays, follows a robot and shows its behaviour and belief', async () => {
  const csv = path.join(tmp, 'trial.csv');
  const html = path.join(tmp, 'trial.html');
  run(['sim', 'graphs/semantic_search.fcm', 'worlds/four_rooms.world', '--graph', 'semantic_search',
    '--knowledge', 'one_to_one', '--robots', '6', '--seed', '4', '--max-time', '120',
    '--trace', csv, '--trace-belief', '--html', html]);
  const rows = readCsv(csv);
  const { page, errors, requests } = await open(pathToFileURL(html).href);

  const tickOf = async () => Number((await page.textContent('#tick')).match(/tick (\d+)/)[1]);
  assert.equal(await tickOf(), 0);
  await page.selectOption('#speed', '100');
  await page.click('#play');
  await page.waitForFunction(() => /tick [1-9]\d*/.test(document.getElementById('tick').textContent),
    null, { timeout: 10000 });
  await page.click('#play');
  const played = await tickOf();
  assert.ok(played > 0, `the tick counter advanced (${played})`);

  // A known frame: the behaviour and belief in the panel are the trace's for that tick.
  const frame = Math.min(500, await page.evaluate(() => window.viewer.frameCount() - 2));
  await page.evaluate((f) => window.viewer.seek(f), frame);
  const tick = await page.evaluate((f) => window.viewer.frameTick(f), frame);
  assert.equal(await tickOf(), tick);
  await page.click('#step');
  assert.equal(await tickOf(), tick + 1, 'step moves one tick');
  const robot = 2;
  const at = await page.evaluate((r) => window.viewer.robotScreen(r), robot);
  await page.mouse.click(at.x, at.y);
  await page.waitForSelector('#p-behaviour');
  const row = rows.find((r) => Number(r.tick) === tick + 1 && Number(r.robot) === robot);
  assert.ok(row, `the trace has robot ${robot} at tick ${tick + 1}`);
  assert.match(await page.textContent('#panel h2'), new RegExp(`Robot ${robot}\\b`));
  assert.equal((await page.textContent('#p-behaviour')).trim(), row.behaviour || 'none');
  assert.equal((await page.textContent('#p-room')).trim(), row.room || '–');
  for (const state of ['R1', 'R2', 'R3', 'R4']) {
    const shown = Number(await page.textContent(`#p-belief tr[data-name="${state}"] td.v`));
    const traced = Number(row[`belief.${state}`]);
    assert.ok(Math.abs(shown - traced) < 0.002, `belief ${state}: page ${shown}, trace ${traced}`);
  }
  // The behaviour legend names the graph's behaviours.
  const legend = await page.textContent('#legend-behaviours');
  for (const b of new Set(rows.map((r) => r.behaviour).filter(Boolean))) assert.ok(legend.includes(b), b);

  await page.evaluate((f) => window.viewer.seek(f), 900);
  await page.screenshot({ path: screenshot });
  assert.deepEqual(errors, [], 'no console errors');
  assert.deepEqual(requests.filter((u) => !u.startsWith('file:')), [], 'nothing fetched');
  await page.close();
});

test('the panel lists the messages a robot sent and heard, decoded', async () => {
  const csv = path.join(tmp, 'sharing.csv');
  const html = path.join(tmp, 'sharing.html');
  run(['sim', 'graphs/room_sharing.fcm', 'worlds/four_rooms.world', '--knowledge', 'one_to_one',
    '--robots', '6', '--seed', '2', '--max-time', '60', '--trace', csv, '--html', html]);
  const rows = readCsv(csv);
  const row = rows.find((r) => r.heard_messages.includes(' | ')) || rows.find((r) => r.heard_messages);
  assert.ok(row, 'some robot heard a message');
  const { page, errors } = await open(pathToFileURL(html).href);
  const frame = await page.evaluate((t) => {
    for (let f = 0; f < window.viewer.frameCount(); f++) if (window.viewer.frameTick(f) === t) return f;
    return -1;
  }, Number(row.tick));
  assert.ok(frame >= 0, `the page keeps tick ${row.tick}`);
  await page.evaluate(([f, r]) => { window.viewer.seek(f); window.viewer.followRobot(r); }, [frame, Number(row.robot)]);
  await page.waitForSelector('#p-heard');
  assert.equal((await page.textContent('#p-sent')).trim(), row.sent_message || '–');
  const heard = await page.$$eval('#p-heard li', (li) => li.map((x) => x.textContent));
  assert.deepEqual(heard, row.heard_messages.split(' | '));
  assert.match(heard[0], /^robot \d+: estimate R\d \(\d\.\d\d\)$/);
  assert.deepEqual(errors, [], 'no console errors');
  await page.close();
});

test('a world page shows the arena alone, with its legend', async () => {
  const html = path.join(tmp, 'world.html');
  run(['render', 'worlds/four_rooms.world', '--html', html]);
  const { page, errors } = await open(pathToFileURL(html).href);
  const objects = await page.textContent('#legend-objects');
  assert.match(objects, /O1/);
  assert.match(objects, /target/);
  assert.ok(await page.isDisabled('#play'));
  assert.deepEqual(errors, []);
  await page.close();
});

test('--watch --html: the open page reloads itself after a saved edit', async () => {
  // A private copy of the graph and its import, edited below.
  const dir = fs.mkdtempSync(path.join(tmp, 'watch-'));
  for (const f of ['semantic_search.fcm', 'behaviours.fcm']) fs.copyFileSync(path.join(root, 'graphs', f), path.join(dir, f));
  const graph = path.join(dir, 'semantic_search.fcm');
  const child = spawn(fcmsim, ['sim', graph, 'worlds/four_rooms.world', '--graph', 'semantic_search',
    '--knowledge', 'one_to_one', '--robots', '2', '--max-time', '20', '--watch', '--html', path.join(dir, 'w.html')],
  { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  const until = async (pred, what) => {
    for (let i = 0; i < 200 && !pred(); i++) await new Promise((r) => setTimeout(r, 100));
    assert.ok(pred(), `${what}\n${stderr}`);
  };
  try {
    await until(() => /waiting for a change/.test(stderr), 'the first run finishes');
    const url = stderr.match(/page at (http:\/\/127\.0\.0\.1:\d+\/)/)[1];
    const { page, errors, requests } = await open(url);
    const first = await page.evaluate(() => RELOAD);
    const text = fs.readFileSync(graph, 'utf8');
    assert.ok(text.includes('obstacle_avoidance(w = -0.5 m/s)'));
    const reloaded = page.waitForEvent('load', { timeout: 30000 });
    fs.writeFileSync(graph, text.replace('obstacle_avoidance(w = -0.5 m/s)', 'obstacle_avoidance(w = -0.4 m/s)'));
    await reloaded;
    await page.waitForFunction(() => window.viewer && window.viewer.ready, null, { timeout: 20000 });
    assert.equal(await page.evaluate(() => RELOAD), first + 1);
    assert.deepEqual(errors, []);
    assert.deepEqual(requests.filter((u) => !u.startsWith(url)), []);
    await page.close();
  } finally {
    child.kill();
  }
});
