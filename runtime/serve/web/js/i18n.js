// The page's own words in the visitor's language. They are not written here: the server renders
// index.html with every data-msg element filled from the gettext catalogues and puts the whole
// table in <script id="page-messages"> (runtime/serve/page_text.py); another language's table is
// GET /api/messages/<lang>. One source of truth: the catalogues the navigator's sentences are in.

let table = readTable();

function readTable() {
  const el = document.getElementById("page-messages");
  try {
    const data = el ? JSON.parse(el.textContent) : null;
    if (data && data.messages) return { lang: data.lang || document.documentElement.lang || "en", messages: data.messages };
  } catch (err) { /* an unreadable table: the keys are shown, which a test catches */ }
  return { lang: document.documentElement.lang || "en", messages: {} };
}

/** The language the page is shown and speaks its own sentences in. */
export function pageLang() {
  return table.lang;
}

/** The message ``key`` in the page's language, its {placeholders} filled from ``fields``. */
export function t(key, fields = {}) {
  const text = table.messages[key];
  if (text === undefined) return key;
  return text.replace(/\{(\w+)\}/g, (m, name) => (name in fields ? String(fields[name]) : m));
}

/** Show ``key`` in an element, remembered so that a change of language shows it anew. */
export function setMsg(el, key, fields = {}) {
  el.dataset.msg = key;
  if (Object.keys(fields).length) el.dataset.msgFields = JSON.stringify(fields);
  else delete el.dataset.msgFields;
  el.textContent = t(key, fields);
}

function applyAll() {
  document.documentElement.lang = table.lang;
  for (const el of document.querySelectorAll("[data-msg]")) {
    let fields = {};
    try { fields = el.dataset.msgFields ? JSON.parse(el.dataset.msgFields) : {}; } catch (err) { fields = {}; }
    el.textContent = t(el.dataset.msg, fields);
  }
}

/**
 * Show the page in ``lang`` (the session's, from the welcome) when it is not already; resolves
 * true when the language changed. A language the server has no table of leaves the page as it is.
 */
export async function setPageLang(lang) {
  if (!lang || lang === table.lang) return false;
  const resp = await fetch(`/api/messages/${encodeURIComponent(lang)}`);
  if (!resp.ok) return false;
  const data = await resp.json();
  if (!data.messages || data.lang === table.lang) return false;
  table = { lang: data.lang, messages: data.messages };
  applyAll();
  return true;
}
