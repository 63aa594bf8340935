// DOM helpers: one screen at a time, focus on its heading, live-region announcements.

import { pageLang, t } from "./i18n.js";

const SCREENS = ["start", "destination", "consent", "walk", "end"];

export const $ = (id) => document.getElementById(id);

/** Show one screen, hide the others, and move focus to its heading (screen readers read it). */
export function showScreen(name) {
  for (const s of SCREENS) $(`screen-${s}`).hidden = s !== name;
  const h = document.querySelector(`#screen-${name} h1`);
  if (h) h.focus();
  document.body.dataset.screen = name;
}

let politeTimer = null;

/**
 * Tell screen-reader users: "assertive" for turns, warnings and connection news, "polite" for
 * place descriptions. The region is emptied first so that the same sentence is read again.
 */
export function announce(text, assertive, lang = undefined) {
  const region = $(assertive ? "live-assertive" : "live-polite");
  region.lang = lang || pageLang(); // a screen reader reads it with that language's voice
  region.textContent = "";
  clearTimeout(politeTimer);
  politeTimer = setTimeout(() => { region.textContent = text; }, 60);
}

/** Show a text that is not one of the page's messages (the server's sentences, a name). */
export function setText(id, text) {
  const el = $(id);
  delete el.dataset.msg; // (a change of the page's language leaves it as it is)
  delete el.dataset.msgFields;
  el.textContent = text;
}

/**
 * The route needs of a venue with floors as a radio group (a fieldset with a legend: a screen
 * reader says "Route needs between floors, Lift only, radio button, 4 of 4"); hidden without any.
 */
export function renderNeeds(profiles, chosen, onChange) {
  const box = $("needs");
  const list = $("needs-list");
  list.replaceChildren();
  box.hidden = !(profiles && profiles.length);
  for (const p of profiles || []) {
    const div = document.createElement("div");
    div.className = "opt";
    const input = document.createElement("input");
    input.type = "radio";
    input.name = "needs";
    input.id = `needs-${p.id}`;
    input.value = p.id;
    input.checked = p.id === chosen;
    input.addEventListener("change", () => { if (input.checked) onChange(p.id); });
    const label = document.createElement("label");
    label.htmlFor = input.id;
    label.textContent = p.name;
    div.append(input, label);
    list.append(div);
  }
}

/** The destination buttons; onPick(destination) on a tap. A venue with floors: "Map room, First floor". */
export function renderDestinations(destinations, current, onPick) {
  const list = $("dest-list");
  list.replaceChildren();
  for (const d of destinations) {
    const li = document.createElement("li");
    const b = document.createElement("button");
    b.type = "button";
    b.className = "big";
    b.dataset.id = d.id;
    b.textContent = d.level_name ? t("dest.place_level", { name: d.name, level: d.level_name }) : d.name;
    if (d.id === current) {
      const sub = document.createElement("span");
      sub.className = "sub";
      sub.textContent = t("dest.current");
      b.append(sub);
    }
    b.addEventListener("click", () => onPick(d));
    li.append(b);
    list.append(li);
  }
}

const notesSaid = new Set();

/** A note about a missing feature, shown once (returns false when it was already shown). */
export function addNote(key, text) {
  if (notesSaid.has(key)) return false;
  notesSaid.add(key);
  const li = document.createElement("li");
  li.textContent = text;
  $("notes-list").append(li);
  $("notes").hidden = false;
  return true;
}

export function formatMetres(m) {
  if (m === null || m === undefined || !Number.isFinite(m)) return t("walk.unknown");
  const digits = m < 10 ? 1 : 0; // (a decimal comma in Italian)
  const n = (digits ? m : Math.round(m)).toLocaleString(pageLang(), { minimumFractionDigits: digits,
    maximumFractionDigits: digits, useGrouping: false });
  return t("walk.metres", { n });
}
