// A static file server bound to 127.0.0.1 only. Folders are mounted under URL prefixes; nothing
// outside a mounted folder can be reached (no '..', no absolute paths). Optional per-file rewrites
// let the suite tune constants of a served script without touching the installed package.
import http from 'node:http';
import { createReadStream, statSync, readFileSync } from 'node:fs';
import path from 'node:path';

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.json': 'application/json',
  '.gltf': 'model/gltf+json',
  '.glb': 'model/gltf-binary',
  '.bin': 'application/octet-stream',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.jpeg': 'image/jpeg',
  '.wasm': 'application/wasm',
  '.hdr': 'application/octet-stream',
  '.css': 'text/css',
};

export async function startServer() {
  const mounts = new Map(); // prefix -> absolute folder
  const rewrites = new Map(); // absolute file -> (text) => text
  const server = http.createServer((req, res) => {
    try {
      const url = new URL(req.url, 'http://127.0.0.1');
      const parts = decodeURIComponent(url.pathname).split('/').filter(Boolean);
      const root = mounts.get(parts[0]);
      const rel = parts.slice(1);
      if (!root || rel.some((p) => p === '..' || p === '.' || p.includes('\\'))) {
        res.writeHead(404).end('not found');
        return;
      }
      const file = path.join(root, ...rel);
      if (!file.startsWith(root + path.sep) && file !== root) {
        res.writeHead(404).end('not found');
        return;
      }
      const st = statSync(file, { throwIfNoEntry: false });
      if (!st || !st.isFile()) {
        res.writeHead(404).end('not found');
        return;
      }
      const type = TYPES[path.extname(file).toLowerCase()] || 'application/octet-stream';
      const headers = { 'content-type': type, 'cache-control': 'no-store' };
      const rw = rewrites.get(file);
      if (rw) {
        const body = rw(readFileSync(file, 'utf8'));
        res.writeHead(200, headers).end(body);
        return;
      }
      res.writeHead(200, { ...headers, 'content-length': st.size });
      createReadStream(file).pipe(res);
    } catch (e) {
      res.writeHead(500).end(String(e));
    }
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  const { port } = server.address();
  let n = 0;
  return {
    origin: `http://127.0.0.1:${port}`,
    /** Mounts a folder; returns the URL prefix that serves it. */
    mount(folder, name) {
      const abs = path.resolve(folder);
      for (const [k, v] of mounts) if (v === abs) return `/${k}`;
      const key = name || `m${n++}`;
      mounts.set(key, abs);
      return `/${key}`;
    },
    /** URL of a file, mounting its folder when needed. */
    urlOf(file) {
      const abs = path.resolve(file);
      const prefix = this.mount(path.dirname(abs));
      return `${prefix}/${encodeURIComponent(path.basename(abs))}`;
    },
    rewrite(file, fn) {
      rewrites.set(path.resolve(file), fn);
    },
    close: () => new Promise((resolve) => server.close(resolve)),
  };
}
