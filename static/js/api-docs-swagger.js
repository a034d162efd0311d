// Starts Swagger UI on /docs. A file rather than an inline script, so that the page runs
// under a Content-Security-Policy of script-src 'self'.
(function () {
  "use strict";
  var root = document.getElementById("swagger-ui");
  window.ui = SwaggerUIBundle({
    url: root.dataset.openapiUrl,
    domNode: root,
    layout: "BaseLayout",
    deepLinking: true,
    showExtensions: true,
    showCommonExtensions: true,
    presets: [SwaggerUIBundle.presets.apis, SwaggerUIBundle.SwaggerUIStandalonePreset],
    // No online validator: its badge would send the document's address to a third party.
    validatorUrl: null,
  });
})();
