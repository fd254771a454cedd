# Validate the ontologies, SPARQL queries and experiment files on every push and pull request that touches
# them: `kcf validate` (syntax, imports, OWL 2 DL profile, HermiT consistency and unsatisfiable classes, the
# HTL domain checks, SHACL shapes, queries/checks/*.rq, mapping gaps of experiments/*.yaml).
# Findings appear as annotations on the changed lines (--format github); a JUnit report is kept as an artifact.
name: ontologies

on:
  push:
    paths: ["ontologies/**", "queries/**", "experiments/**", "kcf/**", "tools/**", ".github/workflows/ontologies.yml"]
  pull_request:
    paths: ["ontologies/**", "queries/**", "experiments/**", "kcf/**", "tools/**", ".github/workflows/ontologies.yml"]
  workflow_dispatch:

permissions:
  contents: read

jobs:
  validate:
    runs-on: ubuntu-latest
    timeout-minutes: 15
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip

      - name: Java and the OWL API (Debian/Ubuntu packages)
        run: |
          sudo apt-get update
          sudo apt-get install -y --no-install-recommends default-jdk-headless libowlapi-java

      - name: Install kcf
        run: pip install -e .

      - name: kcf validate
        run: kcf validate --format github

      - name: JUnit report
        if: always()
        run: kcf validate --format junit --output reports/kcf-validate.xml || true

      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: kcf-validate-report
          path: reports/kcf-validate.xml

      - name: HTML documentation of the ontologies (pyLODE pages, action and mapping tables)
        if: always()
        run: |
          pip install -e ".[docs]"
          kcf docs --out site

      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: kcf-ontology-docs
          path: site
