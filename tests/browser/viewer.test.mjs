// The replay viewer in a real headless browser: Debian's chromium driven by playwright-core
// (which downloads nothing). Run by `./test` after `cargo test` has built target/debug/fcmsim.
//
// FCMSIM: the binary (default ../../target/debug/fcmsim); SCREENSHOT: where the viewer's
// screenshot goes (default ../../target/viewer.png).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, spawnSync } from 'node:child_process';
import http from 'node:http';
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


// Lets the page finish what a resize or a click started: two animation frames and the panel's
// redraw interval (it redraws at most 8 times a second), so a read sees the new state.
async function settle(page) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  await page.waitForTimeout(200);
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
  // x10: the 120 s trial takes 12 s to play, so a loaded machine's slow second click still
  // pauses it (at x100 it could end, and the click would play it again from the start).
  await page.selectOption('#speed', '10');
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


// A request with a chosen Host header (a browser cannot forge one; DNS rebinding sends the
// attacker's name).
function get(url, host) {
  return new Promise((resolve, reject) => {
    const u = new URL(url);
    http.get({ host: u.hostname, port: u.port, path: u.pathname + u.search, headers: host ? { Host: host } : {} }, (res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => resolve({ status: res.statusCode, body }));
    }).on('error', reject);
  });
}

// Waits for `pred` (polled every 100 ms, up to 20 s); `what` and `log()` explain a failure.
async function until(pred, what, log = () => '') {
  for (let i = 0; i < 200 && !(await pred()); i++) await new Promise((r) => setTimeout(r, 100));
  assert.ok(await pred(), `${what}\n${log()}`);
}

// A hash of a canvas's pixels: overlays are checked by what they change on it.
const canvasHash = (page, id) => page.evaluate((id) => {
  const c = document.getElementById(id), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let h = 0;
  for (let i = 0; i < d.length; i += 4) h = (Math.imul(h, 31) + d[i] + 3 * d[i + 1] + 7 * d[i + 2]) >>> 0;
  return h;
}, id);
// The colour drawn at a screen point of a canvas.
const pixel = (page, id, x, y) => page.evaluate(([id, x, y]) => {
  const c = document.getElementById(id), r = c.getBoundingClientRect(), k = c.width / r.width;
  return Array.from(c.getContext('2d').getImageData(Math.round((x - r.left) * k), Math.round((y - r.top) * k), 1, 1).data);
}, [id, x, y]);

let searchPage = null;
// The six-robot semantic-search trial of the first test, as a page (made once).
function searchTrial() {
  if (!searchPage) {
    searchPage = path.join(tmp, 'search.html');
    run(['sim', 'graphs/semantic_search.fcm', 'worlds/four_rooms.world', '--graph', 'semantic_search',
      '--knowledge', 'one_to_one', '--robots', '6', '--seed', '4', '--max-time', '120', '--html', searchPage]);
  }
  return pathToFileURL(searchPage).href;
}
let sharingPage = null;
// Ten robots sharing room estimates: messages, knowledge, IR contacts.
function sharingTrial() {
  if (!sharingPage) {
    sharingPage = path.join(tmp, 'sharing10.html');
    run(['sim', 'graphs/room_sharing.fcm', 'worlds/four_rooms.world', '--knowledge', 'one_to_one',
      '--robots', '10', '--seed', '2', '--max-time', '60', '--html', sharingPage]);
  }
  return pathToFileURL(sharingPage).href;
}

test('the map is drawn live: nodes coloured by value, selection links, no bias node', async () => {
  const { page, errors } = await open(searchTrial());
  await page.evaluate(() => { window.viewer.seek(600); window.viewer.followRobot(2); });
  await page.click('#tab-map');
  const nodes = await page.evaluate(() => window.viewer.mapNodes());
  assert.ok(nodes.length > 10, 'the map has the plan nodes');
  const one = nodes.filter((n) => n.kind === 'one');
  assert.ok(one.length === 1 && !one[0].shown, 'the bias node is not drawn as a concept');
  assert.ok(nodes.filter((n) => n.kind !== 'one').every((n) => n.shown), 'every other node is');
  // A node's colour follows its value: find one whose value changes a lot over the trial.
  const change = await page.evaluate(() => {
    const v = window.viewer, n = v.mapNodes().filter((x) => x.shown && x.lo >= 0 && x.hi <= 1);
    for (const node of n) {
      let lo = null, hi = null;
      for (let f = 0; f < v.frameCount(); f += 5) {
        const x = v.get('concept' + node.index, f, 2);
        if (x < 0.05 && lo === null) lo = f;
        if (x > 0.9 && hi === null) hi = f;
      }
      if (lo !== null && hi !== null) return { index: node.index, lo, hi };
    }
    return null;
  });
  assert.ok(change, 'some concept of robot 2 goes from below 0.05 to above 0.9');
  const colourAt = async (f) => {
    await page.evaluate((f) => window.viewer.seek(f), f);
    const at = await page.evaluate((i) => window.viewer.mapPixel(i), change.index);
    return pixel(page, 'map', at.x - 18, at.y);
  };
  const low = await colourAt(change.lo), high = await colourAt(change.hi);
  assert.ok(low[0] > 230 && low[1] > 230, `a value near 0 is drawn near white (${low})`);
  assert.ok(high[0] < 120 && high[2] > 140, `a value near 1 is drawn blue (${high})`);
  // Selection links are drawn in their own colour: taking them away changes the picture.
  const withLinks = await canvasHash(page, 'map');
  const purple = await page.evaluate(() => {
    const c = document.getElementById('map'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 100 && d[i] < 160 && d[i + 1] < 90 && d[i + 2] > 160) n++;
    return n;
  });
  assert.ok(purple > 30, `selection links and instances are purple (${purple} px)`);
  await page.evaluate(() => window.viewer.dropSelects());
  assert.notEqual(await canvasHash(page, 'map'), withLinks, 'the selection links are on the map');
  assert.deepEqual(errors, []);
  await page.close();
});

test('the panel hides the bias concept, shows indices as numbers and negative values as bars', async () => {
  const { page, errors } = await open(searchTrial());
  // A robot and frame where some concept is negative.
  const neg = await page.evaluate(() => {
    const v = window.viewer, T = JSON.parse(document.getElementById('trial').textContent);
    for (let f = 0; f < v.frameCount(); f++) for (let r = 0; r < 6; r++) for (let k = 0; k < T.meta.concepts.length; k++) {
      if (v.get('concept' + k, f, r) < -0.1) return { f, r, name: T.meta.concepts[k] };
    }
    return null;
  });
  assert.ok(neg, 'some concept goes negative');
  await page.evaluate(({ f, r }) => { window.viewer.seek(f); window.viewer.followRobot(r); }, neg);
  const names = await page.$$eval('#p-concepts tr', (rows) => rows.map((r) => r.dataset.name));
  assert.ok(!names.includes('1'), 'no concept named 1');
  assert.ok(names.includes('room.state'));
  const state = await page.$eval('#p-concepts tr[data-name="room.state"]', (tr) => ({ bar: !!tr.querySelector('.bar'), v: tr.querySelector('td.v').textContent }));
  assert.deepEqual([state.bar, /^\d+$/.test(state.v)], [false, true], `room.state is an index: a number, no bar (${state.v})`);
  const bar = await page.$eval(`#p-concepts tr[data-name="${neg.name}"] .bar i`, (i) => ({ neg: i.classList.contains('neg'), w: parseFloat(i.style.width) }));
  assert.ok(bar.neg && bar.w > 4, `${neg.name} < 0 is drawn as a red bar left of the middle (${JSON.stringify(bar)})`);
  assert.deepEqual(errors, []);
  await page.close();
});

test('values over time: the followed robot and the swarm, with a cursor at the slider', async () => {
  const { page, errors } = await open(searchTrial());
  await page.evaluate(() => { window.viewer.seek(600); window.viewer.followRobot(2); });
  const series = await page.evaluate(() => window.viewer.plotSeries());
  assert.deepEqual(series.map((s) => s.name), ['belief R1', 'belief R2', 'belief R3', 'belief R4']);
  const direct = await page.evaluate(() => window.viewer.get('belief2', 300, 2));
  assert.ok(Math.abs(series[2].ys[300] - direct) < 1e-6, 'the curve is the belief of robot 2');
  // Clicking a concept row adds it to the plot.
  await page.click('#p-concepts tr[data-name="room.confidence"]');
  assert.ok((await page.evaluate(() => window.viewer.plotSeries().map((s) => s.name))).includes('room.confidence'));
  // The cursor follows the slider, and a click on a plot moves the slider there.
  const x300 = await page.evaluate(() => { window.viewer.seek(300); return window.viewer.cursorX('robot'); });
  const x900 = await page.evaluate(() => { window.viewer.seek(900); return window.viewer.cursorX('robot'); });
  assert.ok(x900 > x300 + 50, `the cursor moves (${x300} -> ${x900})`);
  const box = await page.$eval('#plot-robot', (c) => { const r = c.getBoundingClientRect(); return { y: r.top + r.height / 2, left: r.left, width: r.width }; });
  // At the slider's frame: 900 of the frames, after the plot's left margin of 30 px.
  const expect = box.left + 30 + (box.width - 38) * 900 / (await page.evaluate(() => window.viewer.frameCount() - 1));
  assert.ok(Math.abs(x900 - expect) < 2, `the cursor is at the slider's frame (${x900}, ${expect})`);
  assert.equal(await page.isVisible('#cursor-robot'), true);
  await page.mouse.click(x300, box.y);
  const f = await page.evaluate(() => window.viewer.frame);
  assert.ok(Math.abs(f - 300) <= 3, `a click on the plot seeks (${f})`);
  // The swarm: robots per behaviour add up to at most the swarm; found counts the flags.
  const swarm = await page.evaluate(() => window.viewer.swarm());
  const names = swarm.map((c) => c.name);
  assert.deepEqual(names.slice(-3), ['found', 'knowing', 'messages sent']);
  const counts = await page.evaluate(() => {
    const v = window.viewer, out = [];
    for (const f of [0, 400, 1100]) {
      let found = 0, knows = 0;
      for (let r = 0; r < 6; r++) { found += v.get('flags', f, r) & 1; knows += (v.get('flags', f, r) >> 1) & 1; }
      out.push([f, found, knows]);
    }
    return out;
  });
  const by = Object.fromEntries(swarm.map((c) => [c.name, c.ys]));
  for (const [f, found, knows] of counts) {
    assert.equal(by.found[f], found);
    assert.equal(by.knowing[f], knows);
    const sum = swarm.slice(0, -3).reduce((a, c) => a + c.ys[f], 0);
    assert.ok(sum <= 6 && sum >= 5, `robots per behaviour at frame ${f}: ${sum}`);
  }
  assert.deepEqual(errors, []);
  await page.close();
});

test('overlays: numbers, trails, message links, knowledge, ranges, IR rays; zoom and pan', async () => {
  const { page, errors } = await open(sharingTrial());
  // A frame where some robot hears a message and some robot holds knowledge.
  const f = await page.evaluate(() => {
    const v = window.viewer;
    for (let f = 50; f < v.frameCount(); f++) {
      let heard = false, knows = false;
      for (let r = 0; r < 10; r++) { heard ||= v.get('heard', f, r) > 0; knows ||= (v.get('flags', f, r) & 2) > 0; }
      if (heard && knows) return f;
    }
    return -1;
  });
  assert.ok(f > 0, 'some frame has a message and knowledge');
  await page.evaluate((f) => window.viewer.seek(f), f);
  for (const name of ['numbers', 'trails', 'links', 'knows', 'ranges', 'ir']) {
    await page.evaluate((n) => window.viewer.setOverlay(n, true), name);
    const on = await canvasHash(page, 'view');
    await page.evaluate((n) => window.viewer.setOverlay(n, false), name);
    const off = await canvasHash(page, 'view');
    assert.notEqual(on, off, `the ${name} overlay draws something`);
    assert.equal(await page.isChecked(`#o-${name}`), false, `${name} has its checkbox`);
  }
  // Zoom about the pointer: the robot under it stays under it and grows apart from the others.
  const before = await page.evaluate(() => [window.viewer.robotScreen(0), window.viewer.robotScreen(1)]);
  await page.mouse.move(before[0].x, before[0].y);
  await page.mouse.wheel(0, -400);
  await until(() => page.evaluate(() => window.viewer.zoom.k > 1.5), 'the wheel zooms in');
  const after = await page.evaluate(() => [window.viewer.robotScreen(0), window.viewer.robotScreen(1)]);
  assert.ok(Math.hypot(after[0].x - before[0].x, after[0].y - before[0].y) < 2, 'the point under the pointer stays');
  assert.ok(Math.hypot(after[1].x - after[0].x, after[1].y - after[0].y) > 1.4 * Math.hypot(before[1].x - before[0].x, before[1].y - before[0].y));
  // Pan by dragging; a drag does not follow a robot.
  await page.mouse.move(after[0].x + 5, after[0].y + 5);
  await page.mouse.down();
  await page.mouse.move(after[0].x + 45, after[0].y + 35, { steps: 5 });
  await page.mouse.up();
  const panned = await page.evaluate(() => window.viewer.robotScreen(0));
  assert.ok(Math.abs(panned.x - after[0].x - 40) < 2 && Math.abs(panned.y - after[0].y - 30) < 2, 'dragging pans');
  assert.equal(await page.evaluate(() => window.viewer.follow), null);
  await page.mouse.click(panned.x, panned.y);
  assert.equal(await page.evaluate(() => window.viewer.follow), 0, 'a click still follows the robot');
  await page.click('#fit');
  assert.equal(await page.evaluate(() => window.viewer.zoom.k), 1);
  assert.deepEqual(errors, []);
  await page.close();
});

test('gateways are drawn as openings and in the legend; the target swatch is red; the panel fits 700 px', async () => {
  const { page, errors } = await open(searchTrial());
  await page.setViewportSize({ width: 1280, height: 700 });
  await settle(page);
  const gate = await page.evaluate(() => {
    const T = JSON.parse(document.getElementById('trial').textContent);
    const g = T.meta.scene.paint.find((p) => p.kind === 'gateway');
    return window.viewer.worldScreen((g.rect[0] + g.rect[2]) / 2, (g.rect[1] + g.rect[3]) / 2);
  });
  const ink = await pixel(page, 'view', gate.x, gate.y);
  assert.ok(ink[0] > 150 && ink[1] > 150 && ink[2] > 150, `a gateway's middle is light, an opening (${ink})`);
  assert.match(await page.textContent('#lg-gateway'), /gateway/);
  const swatch = await page.$eval('#lg-target .sw', (s) => getComputedStyle(s).backgroundColor);
  assert.equal(swatch, 'rgb(255, 0, 0)', 'the legend shows the target in its colour');
  await page.evaluate(() => window.viewer.followRobot(3));
  await settle(page);
  const belief = await page.$eval('#p-belief', (b) => b.getBoundingClientRect().bottom);
  assert.ok(belief <= 700, `the belief is above the fold at 700 px (bottom ${belief})`);
  assert.ok(await page.evaluate(() => document.documentElement.scrollHeight <= 700), 'the page does not scroll');
  assert.deepEqual(errors, []);
  await page.close();
});

test('embedded JSON escapes < > & and U+2028/9; esc() escapes quotes; replay refuses odd names', async () => {
  // A source path that would end the data script or open a comment in it.
  const dir = path.join(tmp, 'x<!--<script>\u2028&\u2029');
  fs.mkdirSync(dir);
  for (const f of ['semantic_search.fcm', 'behaviours.fcm']) fs.copyFileSync(path.join(root, 'graphs', f), path.join(dir, f));
  const html = path.join(tmp, 'odd-path.html');
  run(['sim', path.join(dir, 'semantic_search.fcm'), 'worlds/four_rooms.world', '--graph', 'semantic_search',
    '--robots', '2', '--max-time', '5', '--html', html]);
  const text = fs.readFileSync(html, 'utf8');
  const start = text.indexOf('<script id="trial" type="application/json">') + 43;
  const data = text.slice(start, text.indexOf('</script>', start));
  assert.ok(!/[<>&\u2028\u2029]/.test(data), 'no raw < > & U+2028 U+2029 in the data');
  const { page, errors } = await open(pathToFileURL(html).href);
  const sources = await page.evaluate(() => JSON.parse(document.getElementById('trial').textContent).meta.sources);
  assert.ok(sources.some((s) => s.includes('x<!--<script>\u2028&\u2029')), 'the path reads back unchanged');
  assert.equal(await page.evaluate(() => window.viewer.esc(`"'<>&`)), '&quot;&#39;&lt;&gt;&amp;');
  assert.deepEqual(errors, []);
  await page.close();
  // A side-car naming a state with markup in it is refused.
  const csv = path.join(tmp, 'odd.csv');
  run(['sim', 'graphs/semantic_search.fcm', 'worlds/four_rooms.world', '--graph', 'semantic_search',
    '--knowledge', 'one_to_one', '--robots', '2', '--max-time', '5', '--trace', csv]);
  const side = JSON.parse(fs.readFileSync(csv + '.json', 'utf8'));
  side.states[0] = 'R1" onmouseover="alert(1)';
  fs.writeFileSync(csv + '.json', JSON.stringify(side));
  const r = spawnSync(fcmsim, ['replay', csv, '-o', path.join(tmp, 'odd-replay.html')], { cwd: root, encoding: 'utf8' });
  assert.equal(r.status, 2, r.stderr);
  assert.match(r.stderr, /names a state "R1\\" onmouseover=\\"alert\(1\)", which is not a name/);
  assert.ok(!fs.existsSync(path.join(tmp, 'odd-replay.html')));
});

test('--watch --html: reloads keeping its place, shows a failed save, compares with the previous run', async () => {
  // A private copy of the graph and its import, edited below.
  const dir = fs.mkdtempSync(path.join(tmp, 'watch-'));
  for (const f of ['semantic_search.fcm', 'behaviours.fcm']) fs.copyFileSync(path.join(root, 'graphs', f), path.join(dir, f));
  const graph = path.join(dir, 'semantic_search.fcm');
  const child = spawn(fcmsim, ['sim', graph, 'worlds/four_rooms.world', '--graph', 'semantic_search',
    '--knowledge', 'one_to_one', '--robots', '2', '--max-time', '20', '--watch', '--html', path.join(dir, 'w.html')],
  { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  const runs = () => (stderr.match(/waiting for a change/g) || []).length;
  try {
    await until(() => runs() >= 1, 'the first run finishes', () => stderr);
    const url = stderr.match(/page at (http:\/\/127\.0\.0\.1:\d+\/)/)[1];
    // The server answers only to its own address (DNS rebinding).
    const port = new URL(url).port;
    assert.equal((await get(url, `evil.example:${port}`)).status, 403);
    assert.equal((await get(url + 'status', `localhost:${port}`)).status, 200);
    const { page, errors, requests } = await open(url);
    const first = await page.evaluate(() => RELOAD);
    assert.equal(await page.evaluate(() => JSON.parse(document.getElementById('trial').textContent).previous), null);
    // A place to keep: a robot, a frame, a speed, an overlay, the map tab.
    await page.evaluate(() => { window.viewer.followRobot(1); window.viewer.seek(77); window.viewer.setOverlay('ir', true); });
    await page.selectOption('#speed', '100');
    await page.click('#tab-map');
    const tick = await page.evaluate(() => window.viewer.frameTick(77));
    // A save that fails to check: the page shows the diagnostics over the old run.
    const text = fs.readFileSync(graph, 'utf8');
    assert.ok(text.includes('obstacle_avoidance(w = -0.5 m/s)'));
    fs.writeFileSync(graph, text.replace('obstacle_avoidance(w = -0.5 m/s)', 'obstacle_avoidance(w = -0.5 m/s'));
    await page.waitForSelector('#error', { state: 'visible', timeout: 20000 });
    const shown = await page.textContent('#error-text');
    assert.match(shown, /error/);
    assert.match(shown, /semantic_search\.fcm/, `the diagnostics name the file:\n${shown}`);
    assert.equal(await page.evaluate(() => RELOAD), first, 'the old run stays');
    // Fixed, with an edit: the page reloads where it was, beside the previous run.
    const saved = Date.now();
    const reloaded = page.waitForEvent('load', { timeout: 30000 });
    fs.writeFileSync(graph, text.replace('obstacle_avoidance(w = -0.5 m/s)', 'obstacle_avoidance(w = -0.4 m/s)'));
    await reloaded;
    await page.waitForFunction(() => window.viewer && window.viewer.ready, null, { timeout: 20000 });
    console.log(`# save to new page: ${Date.now() - saved} ms`);
    assert.ok(await page.evaluate(() => RELOAD) > first);
    assert.equal(await page.isVisible('#error'), false, 'the error is gone');
    assert.deepEqual(await page.evaluate(() => [window.viewer.follow, window.viewer.frameTick(window.viewer.frame), window.viewer.speed, window.viewer.overlays.ir, window.viewer.tab]),
      [1, tick, 100, true, 'map'], 'the followed robot, time, speed, overlays and tab are kept');
    assert.equal(await page.inputValue('#speed'), '100');
    const T = await page.evaluate(() => JSON.parse(document.getElementById('trial').textContent));
    assert.ok(T.previous && T.previous.robots === 2, 'the previous run is on the page');
    assert.ok(Array.isArray(T.diverge), 'the runs diverge (another avoidance weight)');
    assert.match(await page.textContent('#diverge'), new RegExp(`from tick ${T.diverge[0]}\\b`));
    assert.ok(await page.isVisible('#diverge-mark'), 'the slider marks the first diverging tick');
    await page.click('#diverge-go');
    assert.equal(await page.evaluate(() => window.viewer.frameTick(window.viewer.frame)), T.diverge[0]);
    // The previous run is drawn: turning it off changes the picture.
    const on = await canvasHash(page, 'view');
    await page.evaluate(() => window.viewer.setOverlay('previous', false));
    assert.notEqual(await canvasHash(page, 'view'), on);
    assert.deepEqual(errors, []);
    assert.deepEqual(requests.filter((u) => !u.startsWith(url)), []);
    await page.close();
  } finally {
    child.kill();
  }
});

test('fcmsim serve: the report in the browser, each trial and sanity row a replay made on demand', async () => {
  const dir = fs.mkdtempSync(path.join(tmp, 'serve-'));
  const exp = path.join(dir, 'mini.ron');
  fs.writeFileSync(exp, `Experiment(
    name: "mini", description: "Two short conditions for the browser test of fcmsim serve.",
    seed: 5, trials: 3, max_time: 30, stop: AllFound,
    sources: ${JSON.stringify(['graphs/semantic_search.fcm', 'graphs/room_sharing.fcm', 'worlds/four_rooms.world'].map((f) => path.join(root, f)))},
    defaults: (overrides: {"sim.proximity_noise": 0.05}, world: "four_rooms", layout: "one_to_one",
      knowledge: Prior("one_to_one"), robots: 3),
    conditions: [(name: "sharing", graph: "room_sharing"), (name: "no sharing", graph: "semantic_search")],
  )`);
  const out = path.join(dir, 'run');
  run(['run', exp, '-q', '--out', out]);
  const trials = readCsv(path.join(out, 'trials.csv'));
  const child = spawn(fcmsim, ['serve', out, '--experiment', exp], { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  child.stderr.on('data', (d) => { stderr += d; });
  try {
    await until(() => /at http:\/\/127\.0\.0\.1:\d+\//.test(stderr), 'the server starts', () => stderr);
    const url = stderr.match(/at (http:\/\/127\.0\.0\.1:\d+\/)/)[1];
    assert.equal((await get(url, `attacker.example:${new URL(url).port}`)).status, 403);
    const page = await browser.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(url);
    assert.match(await page.textContent('h1'), /mini/);
    const dots = await page.$$eval('a.trial', (a) => a.map((x) => [x.dataset.condition, x.dataset.trial, x.getAttribute('href')]));
    assert.equal(dots.length, 6, 'one dot per trial');
    assert.ok(dots.some(([c, t, h]) => c === 'no sharing' && t === '2' && h === '/replay?condition=no%20sharing&trial=2'));
    // A dot opens that trial's replay, re-run from its seed.
    const opened = page.context().waitForEvent('page');
    await page.click('a.trial[data-condition="no sharing"][data-trial="2"]');
    const replay = await opened;
    await replay.waitForFunction(() => window.viewer && window.viewer.ready, null, { timeout: 30000 });
    // trials.csv writes seeds as `x` and 16 hex digits (exact in every reader); the title in decimal.
    const written = trials.find((r) => r.condition === 'no sharing' && r.trial === '2').seed;
    const seed = written.startsWith('x') ? BigInt(`0x${written.slice(1)}`).toString() : written;
    assert.match(await replay.title(), new RegExp(`seed ${seed}$`), 'the trial of that seed');
    assert.match(stderr, /same results as trial 2 of `no sharing`/);
    await replay.close();
    // Each sanity row links to a replay too.
    const rows = await page.$$eval('#sanity-trials tr.sanity', (tr) => tr.map((r) => r.querySelectorAll('a[href^="/replay?"]').length));
    assert.ok(rows.length >= 8 && rows.every((n) => n >= 1), `every sanity row has a replay link (${rows})`);
    const reportRows = await page.$$eval('td.replay a', (a) => a.map((x) => x.getAttribute('href')));
    assert.equal(reportRows.length, 2, "the report's sanity table links each condition");
    const bad = await get(url + 'replay?condition=nope&trial=0');
    assert.equal(bad.status, 500);
    assert.match(bad.body, /no condition `nope`/);
    assert.equal((await get(url + 'plot/..%2Ftrials.csv')).status, 404, 'nothing outside the plots');
    assert.deepEqual(errors, []);
    await page.close();
  } finally {
    child.kill();
  }
});

test('fcmsim render --gif: an animation drawn headless as the page draws it, over a time span', async () => {
  const csv = path.join(tmp, 'anim.csv');
  run(['sim', 'graphs/room_sharing.fcm', 'worlds/four_rooms.world', '--knowledge', 'one_to_one',
    '--robots', '4', '--seed', '2', '--max-time', '30', '--trace', csv]);
  const gif = path.join(tmp, 'anim.gif');
  // 10 s to 20 s at 10 trial seconds a second, 10 frames a second: 11 frames.
  const r = run(['render', '--trace', csv, '--gif', gif, '--start', '10', '--end', '20', '--width', '400']);
  assert.match(r.stderr, /11 frames/);
  const side = JSON.parse(fs.readFileSync(csv + '.json', 'utf8'));
  const rows = readCsv(csv);
  // Decode it in the browser (WebCodecs) and look at the first and last frames.
  const page = await browser.newPage();
  await page.goto(pathToFileURL(path.join(root, 'tests/browser/package.json')).href);
  const shown = await page.evaluate(async ([b64, scene, poses]) => {
    const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const dec = new ImageDecoder({ data: bytes, type: 'image/gif' });
    await dec.tracks.ready;
    const out = { frames: dec.tracks.selectedTrack.frameCount, at: [] };
    for (const [index, pose] of [[0, poses[0]], [out.frames - 1, poses[1]]]) {
      const { image } = await dec.decode({ frameIndex: index });
      const c = new OffscreenCanvas(image.displayWidth, image.displayHeight), g = c.getContext('2d');
      g.drawImage(image, 0, 0);
      // The page's mapping: 12 px margin, y up.
      const s = (image.displayWidth - 24) / scene.width;
      const px = (x, y, dx = 0) => Array.from(g.getImageData(Math.round(12 + x * s + dx), Math.round(12 + (scene.height - y) * s), 1, 1).data.slice(0, 3));
      const gate = scene.paint.find((p) => p.kind === 'gateway').rect, t = scene.target;
      out.width = image.displayWidth;
      // 4 px right of a robot's centre: its body (beside the knowledge mark), never the floor.
      out.at.push({ robot: px(pose[0], pose[1], 4), target: px(t[0], t[1]), gateway: px((gate[0] + gate[2]) / 2, (gate[1] + gate[3]) / 2) });
    }
    return out;
  }, [fs.readFileSync(gif).toString('base64'), side.scene,
    [100, 200].map((t) => { const w = rows.find((x) => Number(x.tick) === t && x.robot === '0'); return [Number(w.x), Number(w.y)]; })]);
  assert.equal(shown.frames, 11);
  assert.equal(shown.width, 400);
  for (const at of shown.at) {
    assert.deepEqual(at.target, [255, 0, 0], 'the target in its colour');
    assert.ok(at.gateway.every((v) => v > 150), `a gateway is an opening (${at.gateway})`);
    assert.ok(!at.robot.every((v) => v > 240), `robot 0 is drawn where the trace has it (${at.robot})`);
  }
  await page.close();
  // A span with no frame is an error, not an empty file.
  const bad = spawnSync(fcmsim, ['render', '--trace', csv, '--gif', path.join(tmp, 'none.gif'), '--start', '500'], { cwd: root, encoding: 'utf8' });
  assert.equal(bad.status, 2);
  assert.match(bad.stderr, /no recorded frame/);
});
