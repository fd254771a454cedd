# pre-commit hook: run `kcf validate` when an ontology, query, catalog or experiment file changes.
# `language: system`: the hook uses the kcf installed in your environment (pip install -e <kcf checkout>)
# and the system Java (apt-get install default-jdk-headless libowlapi-java): the OWL 2 DL profile and HermiT
# checks need a JDK, which pre-commit cannot install. It validates the working tree's ontologies/, queries/
# and experiments/ as a whole (imports and mappings span files), so it does not pass the changed file names.
- id: kcf-validate
  name: kcf validate (ontologies, queries, experiments)
  description: OWL syntax and imports, OWL 2 DL profile, consistency, HTL domain checks, SHACL, check queries.
  entry: kcf validate
  language: system
  pass_filenames: false
  files: '\.(ttl|owl|owx|rdf|nt|n3|jsonld|rq|ya?ml|xml)$'
  types: [file]
