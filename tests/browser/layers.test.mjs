// The page's module folders as layers (docs/page.md, the folder table): a
// module imports from its own folder and from folders above it in that
// table, never from one below, and every folder of web/js/ is in the table.
// Run in Node without a browser or a server: it reads the files.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';

const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const jsRoot = path.join(repoRoot, 'web', 'js');

// The folders in the order of docs/page.md's table: the first is imported
// by all the others, the last by none.
function documentedFolders() {
  const doc = fs.readFileSync(path.join(repoRoot, 'docs', 'page.md'), 'utf8');
  const lines = doc.split('\n');
  const header = lines.findIndex((l) => l.startsWith('| folder |'));
  assert.ok(header >= 0, 'docs/page.md has a "| folder |" table');
  const folders = [];
  for (const line of lines.slice(header + 2)) {
    const row = /^\| `([a-z_]+)\/` \|/.exec(line);
    if (!row) break;
    folders.push(row[1]);
  }
  return folders;
}

// Every relative import and re-export of a module's source, as written.
function importsOf(source) {
  const specs = [];
  const re = /(?:^|\n)\s*(?:import|export)\s+(?:[^'";]*?\sfrom\s+)?'([^']+)'/g;
  for (let m = re.exec(source); m; m = re.exec(source)) specs.push(m[1]);
  return specs;
}

function modulesOf(folder) {
  return fs.readdirSync(path.join(jsRoot, folder)).filter((f) => f.endsWith('.js'));
}

test('every folder of web/js is a layer in docs/page.md, and no module sits outside one', () => {
  const folders = documentedFolders();
  const entries = fs.readdirSync(jsRoot, { withFileTypes: true });
  const loose = entries.filter((e) => e.isFile()).map((e) => e.name);
  assert.deepEqual(loose, [], 'modules directly in web/js/');
  const present = entries.filter((e) => e.isDirectory()).map((e) => e.name).sort();
  assert.deepEqual(present, [...folders].sort(), 'the folders of web/js/ against the table');
  for (const folder of folders) assert.ok(modulesOf(folder).length > 0, `${folder}/ holds modules`);
});

test('modules import only from their own folder and the folders above it', () => {
  const folders = documentedFolders();
  const rank = new Map(folders.map((f, i) => [f, i]));
  const wrong = [];
  for (const folder of folders) {
    for (const file of modulesOf(folder)) {
      const from = path.join(jsRoot, folder, file);
      for (const spec of importsOf(fs.readFileSync(from, 'utf8'))) {
        const where = `${folder}/${file} imports '${spec}'`;
        assert.ok(spec.startsWith('./') || spec.startsWith('../'), `${where}: only relative imports`);
        const target = path.resolve(path.dirname(from), spec);
        assert.ok(fs.existsSync(target), `${where}: no such module`);
        const [targetFolder] = path.relative(jsRoot, target).split(path.sep);
        assert.ok(rank.has(targetFolder), `${where}: outside the layers`);
        if (rank.get(targetFolder) > rank.get(folder)) wrong.push(`${where}, a folder below ${folder}/`);
      }
    }
  }
  assert.deepEqual(wrong, []);
});

test('the import reader sees every form the page uses', () => {
  const source = [
    "import { a } from './a.js';",
    'import {',
    '  b, c,',
    "} from '../net/b.js';",
    "export { d } from './d.js';",
    "import './side.js';",
    "const s = 'import nothing';",
  ].join('\n');
  assert.deepEqual(importsOf(source), ['./a.js', '../net/b.js', './d.js', './side.js']);
});
