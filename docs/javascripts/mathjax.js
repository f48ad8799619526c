// MathJax for pymdownx.arithmatex (generic mode): $...$ and $$...$$ in the science pages. MathJax itself is
// not bundled: without it (offline) the TeX shows as written.
window.MathJax = {
  tex: {inlineMath: [["\\(", "\\)"]], displayMath: [["\\[", "\\]"]], processEscapes: true, processEnvironments: true},
  options: {ignoreHtmlClass: ".*|", processHtmlClass: "arithmatex"}
};
