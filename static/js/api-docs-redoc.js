// Starts ReDoc on /redoc. A file rather than an inline script, so that the page runs
// under a Content-Security-Policy of script-src 'self'.
(function () {
  "use strict";
  var root = document.getElementById("redoc");
  Redoc.init(
    root.dataset.openapiUrl,
    {
      // ReDoc's search runs in a worker made from a blob: URL, which script-src 'self'
      // forbids; /docs has a filter, and the browser's own find works here.
      disableSearch: true,
    },
    root
  );
})();
