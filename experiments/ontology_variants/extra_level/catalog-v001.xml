<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<!-- Protégé XML catalog: maps each kcf ontology IRI to its local file, so that Protégé and kcf resolve
     owl:imports offline. kcf reads this file itself; add a line here when you add an ontology file. -->
<catalog prefer="public" xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">
    <uri id="kcf core" name="https://w3id.org/kcf/core" uri="core.ttl"/>
    <uri id="kcf actions" name="https://w3id.org/kcf/actions" uri="actions.ttl"/>
    <uri id="kcf states" name="https://w3id.org/kcf/states" uri="states.ttl"/>
    <uri id="kcf agents" name="https://w3id.org/kcf/agents" uri="agents.ttl"/>
    <uri id="kcf umbrella" name="https://w3id.org/kcf" uri="kcf.ttl"/>
    <!-- the version IRIs, for imports written with them -->
    <uri id="kcf core 0.1.0" name="https://w3id.org/kcf/core/0.1.0" uri="core.ttl"/>
    <uri id="kcf actions 0.1.0" name="https://w3id.org/kcf/actions/0.1.0" uri="actions.ttl"/>
    <uri id="kcf states 0.1.0" name="https://w3id.org/kcf/states/0.1.0" uri="states.ttl"/>
    <uri id="kcf agents 0.1.0" name="https://w3id.org/kcf/agents/0.1.0" uri="agents.ttl"/>
    <uri id="kcf umbrella 0.1.0" name="https://w3id.org/kcf/0.1.0" uri="kcf.ttl"/>
</catalog>
