// The VS Code extension's client (`../extension.js`) and manifest (`../package.json`), under
// node alone: `vscode` and `vscode-languageclient` are replaced by recording stand-ins, so
// this checks what the extension asks of them (the server command, the documents it serves,
// the file watcher, the restart on a settings change, the error shown when the binary is
// missing), not VS Code itself, which cannot run here. Run from ./test.
'use strict';

const test = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const Module = require('node:module');

const root = path.join(__dirname, '..');

/** Loads extension.js with stand-ins; returns it and what it did. */
function load({ serverPath = undefined, startFails = false } = {}) {
  const seen = { clients: [], errors: [], watchers: [], configListeners: [], stopped: 0 };
  let setting = serverPath;
  const vscode = {
    workspace: {
      getConfiguration: (section) => ({
        get: (key) => (section === 'fcmsim' && key === 'server.path' ? setting : undefined),
      }),
      createFileSystemWatcher: (glob) => {
        seen.watchers.push(glob);
        return { glob };
      },
      onDidChangeConfiguration: (f) => {
        seen.configListeners.push(f);
        return { dispose() {} };
      },
    },
    window: { showErrorMessage: (m) => seen.errors.push(m) },
  };
  class LanguageClient {
    constructor(id, name, serverOptions, clientOptions) {
      Object.assign(this, { id, name, serverOptions, clientOptions });
      seen.clients.push(this);
    }
    start() {
      return startFails ? Promise.reject(new Error('spawn fcmsim ENOENT')) : Promise.resolve();
    }
    stop() {
      seen.stopped += 1;
      return Promise.resolve();
    }
  }
  const client = { LanguageClient, TransportKind: { stdio: 0 } };
  const original = Module._load;
  Module._load = function (request, ...rest) {
    if (request === 'vscode') return vscode;
    if (request === 'vscode-languageclient/node') return client;
    return original.call(this, request, ...rest);
  };
  try {
    delete require.cache[require.resolve('../extension.js')];
    const ext = require('../extension.js');
    return { ext, seen, set: (v) => (setting = v) };
  } finally {
    Module._load = original;
  }
}

const manifest = JSON.parse(fs.readFileSync(path.join(root, 'package.json'), 'utf8'));

test('activate starts `fcmsim lsp` over stdio for the three languages', async () => {
  const { ext, seen } = load();
  const context = { subscriptions: [] };
  await ext.activate(context);
  assert.equal(seen.clients.length, 1);
  const c = seen.clients[0];
  assert.deepEqual(c.serverOptions.run, { command: 'fcmsim', args: ['lsp'], transport: 0 });
  const languages = c.clientOptions.documentSelector.map((s) => s.language).sort();
  assert.deepEqual(languages, ['fcm', 'fcm-experiment', 'fcm-world']);
  assert.ok(c.clientOptions.documentSelector.every((s) => s.scheme === 'file'));
  // Imports changed on disk are reported to the server.
  assert.deepEqual(seen.watchers, ['**/*.{fcm,world,ron}']);
  assert.equal(context.subscriptions.length, 1, 'the settings listener is disposed with the extension');
});

test('the server path setting is used, and changing it restarts the server', async () => {
  const { ext, seen, set } = load({ serverPath: '/opt/fcmsim/bin/fcmsim' });
  await ext.activate({ subscriptions: [] });
  assert.equal(seen.clients[0].serverOptions.run.command, '/opt/fcmsim/bin/fcmsim');
  set('/elsewhere/fcmsim');
  const [listener] = seen.configListeners;
  await listener({ affectsConfiguration: (s) => s === 'fcmsim.server.path' });
  assert.equal(seen.stopped, 1, 'the old server is stopped');
  assert.equal(seen.clients.length, 2);
  assert.equal(seen.clients[1].serverOptions.run.command, '/elsewhere/fcmsim');
  // Another setting changes nothing.
  await listener({ affectsConfiguration: () => false });
  assert.equal(seen.clients.length, 2);
  await ext.deactivate();
  assert.equal(seen.stopped, 2);
});

test('a binary that cannot start says which setting to change', async () => {
  const { ext, seen } = load({ startFails: true });
  await ext.activate({ subscriptions: [] });
  assert.equal(seen.errors.length, 1);
  assert.match(seen.errors[0], /cannot start `fcmsim lsp`.*ENOENT.*fcmsim\.server\.path/);
});

test('the manifest contributes every language the client serves, with files that exist', () => {
  const { ext, seen } = load();
  ext.activate({ subscriptions: [] });
  const contributed = manifest.contributes.languages.map((l) => l.id);
  for (const s of seen.clients[0].clientOptions.documentSelector) {
    assert.ok(contributed.includes(s.language), `${s.language} is contributed`);
  }
  const byId = Object.fromEntries(manifest.contributes.languages.map((l) => [l.id, l]));
  assert.deepEqual(byId.fcm.extensions, ['.fcm']);
  assert.deepEqual(byId['fcm-world'].extensions, ['.world']);
  // Experiments only under an experiments/ folder, never every .ron on the machine.
  assert.equal(byId['fcm-experiment'].extensions, undefined);
  assert.deepEqual(byId['fcm-experiment'].filenamePatterns, ['**/experiments/*.ron']);
  for (const l of manifest.contributes.languages) {
    assert.ok(fs.existsSync(path.join(root, l.configuration)), l.configuration);
  }
  for (const g of manifest.contributes.grammars) {
    const grammar = JSON.parse(fs.readFileSync(path.join(root, g.path), 'utf8'));
    assert.equal(grammar.scopeName, g.scopeName, g.path);
    assert.ok(contributed.includes(g.language), g.language);
  }
  assert.equal(manifest.main, './extension.js');
  assert.ok(manifest.contributes.configuration.properties['fcmsim.server.path']);
  assert.ok(manifest.dependencies['vscode-languageclient'], 'the client library is a dependency');
});
