// Typeset $...$, $$...$$, \(...\), \[...\] and equation environments with the inlined
// KaTeX, the way Jupyter's MathJax does. Text in <pre>/<code> (code output) is left alone.
document.addEventListener("DOMContentLoaded", function () {
  renderMathInElement(document.body, {
    delimiters: [
      {left: "$$", right: "$$", display: true},
      {left: "\\[", right: "\\]", display: true},
      {left: "\\begin{equation}", right: "\\end{equation}", display: true},
      {left: "\\begin{equation*}", right: "\\end{equation*}", display: true},
      {left: "\\begin{align}", right: "\\end{align}", display: true},
      {left: "\\begin{align*}", right: "\\end{align*}", display: true},
      {left: "\\begin{gather}", right: "\\end{gather}", display: true},
      {left: "$", right: "$", display: false},
      {left: "\\(", right: "\\)", display: false}
    ],
    throwOnError: false,
    trust: false
  });
  document.body.setAttribute("data-math", "rendered");
});
