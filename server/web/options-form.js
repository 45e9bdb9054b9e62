// The options form, generated from the options JSON Schema (proto/schemas/options.schema.json,
// served at /ui/options.schema.json), kept in sync with a raw JSON editor beside it. A field
// left at "default" sends nothing, so the server's defaults (and a preset's) apply. Keys the
// form has no field for (pins, unknown keys) live in the JSON editor and are kept as they are.

const el = (tag, props = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === 'dataset') Object.assign(e.dataset, v);
    else if (k in e) e[k] = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
};

const typeOf = (s) => {
  if (Array.isArray(s.type)) return s.type.find((t) => t !== 'null');
  if (s.type) return s.type;
  if (s.enum) return typeof s.enum[0];
  return undefined;
};

const label = (key) => key.replace(/_/g, ' ');

export class OptionsForm {
  constructor(formEl, jsonEl, errorEl, schema) {
    this.form = formEl;
    this.json = jsonEl;
    this.error = errorEl;
    this.fields = [];  // {path: [...keys], input, type}
    this.form.replaceChildren();
    this.build(schema, [], this.form);
    this.form.addEventListener('input', () => this.toJson());
    this.form.addEventListener('change', () => this.toJson());
    this.json.addEventListener('input', () => this.fromJson());
    this.fromJson();
  }

  build(schema, path, parent) {
    const groups = [];
    for (const [key, s] of Object.entries(schema.properties || {})) {
      const p = [...path, key];
      const id = 'opt-' + p.join('-');
      const type = typeOf(s);
      const help = s.description || '';
      if (type === 'object' && s.properties) {
        groups.push([key, s, p, help]);
        continue;
      }
      let input, kind;
      const consts = (s.oneOf || []).filter((o) => 'const' in o).map((o) => o.const);
      const numeric = (s.oneOf || []).find((o) => o.type === 'number' || o.type === 'integer');
      if (s.enum || type === 'boolean') {
        const values = s.enum || [true, false];
        input = el('select', { id, name: id });
        input.append(el('option', { value: '', textContent: 'default' }));
        for (const v of values) input.append(el('option', { value: JSON.stringify(v), textContent: String(v) }));
        kind = 'select';
      } else if (type === 'number' || type === 'integer') {
        input = el('input', { id, name: id, type: 'number', inputMode: 'decimal', placeholder: 'default' });
        input.step = type === 'integer' ? '1' : 'any';
        if (s.minimum !== undefined) input.min = s.minimum;
        if (s.maximum !== undefined) input.max = s.maximum;
        kind = 'number';
      } else if (consts.length && numeric) {
        // "auto" or a number: a text field taking either.
        input = el('input', { id, name: id, type: 'text', placeholder: 'default: ' + consts.join(' / ') + ' or a number', spellcheck: false });
        kind = 'const-or-number';
        input.dataset.consts = JSON.stringify(consts);
      } else {
        if (type === 'array') {
          parent.append(el('p', { className: 'help', textContent: `${label(key)}: in the JSON editor (${help || 'an array'})` }));
        }
        continue;  // arrays (pins) and free-form values: the JSON editor
      }
      if (help) {
        input.title = help;
        input.setAttribute('aria-description', help);
      }
      this.fields.push({ path: p, input, kind });
      parent.append(el('div', { className: 'opt-field' }, el('label', { htmlFor: id, textContent: label(key) }), input));
    }
    for (const [key, s, p, help] of groups) {
      const box = el('details', { className: 'opt-group' }, el('summary', { textContent: label(key) }));
      if (help) box.append(el('p', { className: 'help', textContent: help }));
      parent.append(box);
      this.build(s, p, box);
    }
  }

  // The editor's document (an object), or null while it does not parse.
  document() {
    const text = this.json.value.trim();
    if (text === '') return {};
    try {
      const doc = JSON.parse(text);
      return doc !== null && typeof doc === 'object' && !Array.isArray(doc) ? doc : null;
    } catch (e) {
      return null;
    }
  }

  // The text to send: '' for no options.
  text() {
    const doc = this.document();
    if (doc !== null && Object.keys(doc).length === 0) return '';
    return this.json.value.trim();
  }

  setText(text) {
    this.json.value = text;
    this.fromJson();
  }

  toJson() {
    const doc = this.document() || {};
    for (const f of this.fields) {
      const raw = f.input.value;
      let value;
      if (raw === '') value = undefined;
      else if (f.kind === 'select') value = JSON.parse(raw);
      else if (f.kind === 'number') value = Number(raw);
      else value = JSON.parse(f.input.dataset.consts).includes(raw.trim()) || !Number.isFinite(Number(raw)) ? raw.trim() : Number(raw);
      setPath(doc, f.path, value);
    }
    this.json.value = Object.keys(doc).length ? JSON.stringify(doc, null, 2) : '';
    this.showError(null);
  }

  fromJson() {
    const doc = this.document();
    if (doc === null) {
      this.showError('not a JSON object: the form shows the last valid document');
      return;
    }
    this.showError(null);
    for (const f of this.fields) {
      const v = getPath(doc, f.path);
      f.input.value = v === undefined ? '' : f.kind === 'select' ? JSON.stringify(v) : String(v);
      if (f.kind === 'select' && v !== undefined && f.input.value !== JSON.stringify(v)) {
        f.input.value = '';  // a value outside the enum: the server will say so
      }
    }
  }

  showError(message) {
    this.error.textContent = message || '';
    this.error.hidden = !message;
    this.json.setAttribute('aria-invalid', message ? 'true' : 'false');
  }
}

function getPath(doc, path) {
  let o = doc;
  for (const k of path) {
    if (o === null || typeof o !== 'object' || !(k in o)) return undefined;
    o = o[k];
  }
  return o;
}

// Sets (or, for undefined, deletes) doc[path], dropping objects left empty.
function setPath(doc, path, value) {
  const stack = [doc];
  let o = doc;
  for (const k of path.slice(0, -1)) {
    if (o[k] === null || typeof o[k] !== 'object' || Array.isArray(o[k])) {
      if (value === undefined) return;
      o[k] = {};
    }
    o = o[k];
    stack.push(o);
  }
  const last = path[path.length - 1];
  if (value === undefined) delete o[last];
  else o[last] = value;
  for (let i = path.length - 1; i > 0; --i) {
    const parent = stack[i - 1], key = path[i - 1];
    if (Object.keys(parent[key]).length === 0) delete parent[key];
    else break;
  }
}
