// The README's three.js snippet for `_OUTLINE_OFFSET` is the code the conformance page draws
// with (page/line-px.mjs), word for word: node --test tests/conformance/test/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const HERE = path.dirname(fileURLToPath(import.meta.url));

test('the README quotes page/line-px.mjs', () => {
  const file = readFileSync(path.join(HERE, '..', 'page', 'line-px.mjs'), 'utf8');
  const readme = readFileSync(path.join(HERE, '..', '..', '..', 'README.md'), 'utf8');
  const blocks = [...readme.matchAll(/```js\n([\s\S]*?)```/g)].map((m) => m[1]);
  assert.ok(blocks.some((b) => b.includes('outlineInPixels')), 'the README has the snippet');
  assert.ok(blocks.includes(file), 'the README\'s snippet is page/line-px.mjs as it is');
});
