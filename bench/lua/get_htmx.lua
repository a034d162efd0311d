-- GET as htmx does (HX-Request), with $BENCH_TOKEN as the bearer token.
wrk.headers["HX-Request"] = "true"
local token = os.getenv("BENCH_TOKEN")
if token and token ~= "" then
  wrk.headers["Authorization"] = "Bearer " .. token
end
