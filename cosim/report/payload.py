"""Compressed, still self-contained payloads of a report page: plotly.js and the figure data.

plotly.js is 4.8 MB; gzip brings it to 1.47 MB. The page carries it (and the figures' JSON) as
gzip bytes in a base-85 text inside ``<script type="application/x-cosim-gz85">`` elements (not
executed); a small bootstrap decodes the text, inflates it with the browser's built-in
``DecompressionStream('gzip')``, evaluates plotly.js and then draws the figures. Nothing is
fetched from the network.

The alphabet is RFC 1924's base 85 with ``<`` replaced by ``.``, so the text can never close
its script element or open an HTML comment inside it; 5 characters carry 4 bytes (base64:
4 carry 3), a further 6 % off the page.

Compressing plotly.js at level 9 takes about 3 s, so the encoded text is cached per process
and on disk (``$XDG_CACHE_HOME/cosim`` or ``~/.cache/cosim``), keyed by plotly's version.
"""

from __future__ import annotations

import base64
import functools
import gzip
import hashlib
import os
from pathlib import Path

import numpy as np

MIME = "application/x-cosim-gz85"
_FROM = "<"
_TO = "."
ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz!#$%&()*+-;<=>?@^_`{|}~".replace(
    _FROM, _TO
)


_ALPHABET_BYTES = np.frombuffer(ALPHABET.encode("ascii"), dtype=np.uint8)


def b85(data: bytes) -> str:
    """``base64.b85encode(data)`` (unpadded) in the page's alphabet, vectorised: 20x faster
    than the standard library's pure-Python loop on megabytes."""
    pad = -len(data) % 4
    words = np.frombuffer(data + b"\0" * pad, dtype=">u4").astype(np.uint64)
    digits = np.empty((words.size, 5), dtype=np.uint8)
    for i in range(4, -1, -1):
        digits[:, i] = words % 85
        words //= 85
    text = _ALPHABET_BYTES[digits].tobytes()
    return (text[:-pad] if pad else text).decode("ascii")


def encode(data: bytes, level: int = 9) -> str:
    """gzip ``data`` and write it in the page's base-85 alphabet."""
    return b85(gzip.compress(data, compresslevel=level, mtime=0))


def decode(text: str) -> bytes:
    """The inverse of :func:`encode` (tests read the figures of a page with it)."""
    return gzip.decompress(base64.b85decode(text.strip().replace(_TO, _FROM)))


def _cache_dir() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "cosim"


@functools.lru_cache(maxsize=1)
def plotly_payload() -> str:
    """plotly.min.js, gzip'd and base-85 encoded (cached in memory and on disk)."""
    import plotly
    from plotly.offline import get_plotlyjs

    js = get_plotlyjs().encode("utf-8")
    key = hashlib.sha256(js).hexdigest()[:16]
    cached = _cache_dir() / f"plotly-{plotly.__version__}-{key}.gz85"
    try:
        text = cached.read_text(encoding="ascii")
        if text:
            return text
    except OSError:
        pass
    text = encode(js)
    try:
        cached.parent.mkdir(parents=True, exist_ok=True)
        tmp = cached.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text, encoding="ascii")
        tmp.replace(cached)
    except OSError:  # a read-only home: compress again next time
        pass
    return text


def element(element_id: str, text: str) -> str:
    return f'<script type="{MIME}" id="{element_id}">{text}</script>'


#: JavaScript: ``cosimInflate(id)`` -> Promise of the text held by element ``id``.
INFLATE_JS = """
var COSIM_B85 = "@ALPHABET@";
function cosimB85(text) {
  var map = new Int16Array(128).fill(-1), i, j;
  for (i = 0; i < COSIM_B85.length; i++) map[COSIM_B85.charCodeAt(i)] = i;
  var s = text.replace(/\\s+/g, ""), n = s.length, full = Math.floor(n / 5), rest = n % 5;
  var out = new Uint8Array(full * 4 + (rest ? rest - 1 : 0)), o = 0;
  function group(at, len) {
    var acc = 0;
    for (j = 0; j < 5; j++) {
      var c = j < len ? map[s.charCodeAt(at + j)] : 84;
      if (c < 0) throw new Error("bad character in embedded data at " + (at + j));
      acc = acc * 85 + c;
    }
    return acc;
  }
  for (i = 0; i < full; i++) {
    var v = group(i * 5, 5);
    out[o++] = (v >>> 24) & 255; out[o++] = (v >>> 16) & 255;
    out[o++] = (v >>> 8) & 255; out[o++] = v & 255;
  }
  if (rest) {
    var w = group(full * 5, rest), k;
    for (k = 0; k < rest - 1; k++) out[o++] = (w >>> (24 - 8 * k)) & 255;
  }
  return out;
}
function cosimInflate(id) {
  var el = document.getElementById(id);
  if (!el) return Promise.reject(new Error("embedded data #" + id + " is missing"));
  if (typeof DecompressionStream === "undefined")
    return Promise.reject(new Error("this browser has no DecompressionStream (needs Chrome 80, " +
                                    "Firefox 113, Safari 16.4 or newer)"));
  var bytes = cosimB85(el.textContent);
  var stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  return new Response(stream).text();
}
""".replace("@ALPHABET@", ALPHABET.replace("\\", "\\\\").replace('"', '\\"'))


def embedded_figures(page: str) -> list[dict]:
    """The figures (plotly data and layout) a report page carries, decoded (for tests, tools)."""
    import json
    import re

    match = re.search(rf'<script type="{MIME}" id="cosim-figures">(.*?)</script>', page, re.S)
    return json.loads(decode(match.group(1))) if match else []
