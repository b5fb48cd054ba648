// The VS Code client of `fcmsim lsp`: starts the server over stdio for `.fcm` graphs,
// `.world` worlds and the experiment files under an `experiments/` folder, and restarts it
// when the `fcmsim.server.path` setting changes.
'use strict';

const vscode = require('vscode');
const { LanguageClient, TransportKind } = require('vscode-languageclient/node');

let client;

function start() {
  const path = vscode.workspace.getConfiguration('fcmsim').get('server.path') || 'fcmsim';
  const run = { command: path, args: ['lsp'], transport: TransportKind.stdio };
  const serverOptions = { run, debug: run };
  const clientOptions = {
    documentSelector: [
      { scheme: 'file', language: 'fcm' },
      { scheme: 'file', language: 'fcm-world' },
      { scheme: 'file', language: 'fcm-experiment' },
    ],
    synchronize: {
      // Imports changed on disk recheck the graphs that use them.
      fileEvents: vscode.workspace.createFileSystemWatcher('**/*.{fcm,world,ron}'),
    },
  };
  client = new LanguageClient('fcmsim', 'fcmsim', serverOptions, clientOptions);
  return client.start().catch((e) => {
    vscode.window.showErrorMessage(
      `fcmsim: cannot start \`${path} lsp\` (${e.message}). Set "fcmsim.server.path" to the fcmsim binary.`
    );
  });
}

function activate(context) {
  context.subscriptions.push(
    vscode.workspace.onDidChangeConfiguration(async (e) => {
      if (e.affectsConfiguration('fcmsim.server.path')) {
        if (client) {
          await client.stop();
        }
        await start();
      }
    })
  );
  return start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
