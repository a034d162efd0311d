// camcal's own page behaviour, in a file rather than inline attributes, so that every page
// runs under a Content-Security-Policy of script-src 'self'.
(function () {
  "use strict";
  // "Go back" on the error page: the previous page when there is one, else its href.
  document.addEventListener("click", function (event) {
    var link = event.target instanceof Element && event.target.closest("a[data-history-back]");
    if (link && window.history.length > 1) {
      event.preventDefault();
      window.history.back();
    }
  });
})();
