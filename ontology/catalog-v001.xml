<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<!-- Protégé's XML catalog (OASIS XML Catalogs): each ontology IRI of this folder mapped to its file,
     so that opening pragmata.ttl resolves every owl:imports offline. One <uri> per ontology file. -->
<catalog prefer="public" xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">
    <uri id="pragmata" name="https://w3id.org/pragmata" uri="pragmata.ttl"/>
    <uri id="core" name="https://w3id.org/pragmata/core" uri="core.ttl"/>
    <uri id="families" name="https://w3id.org/pragmata/object" uri="families.ttl"/>
    <uri id="hands" name="https://w3id.org/pragmata/hands" uri="hands.ttl"/>
    <uri id="robots" name="https://w3id.org/pragmata/robots" uri="robots.ttl"/>
    <uri id="robots-panda" name="https://w3id.org/pragmata/robots/panda" uri="robots/panda.ttl"/>
    <uri id="robots-pr2" name="https://w3id.org/pragmata/robots/pr2" uri="robots/pr2.ttl"/>
    <uri id="objects-kitchen" name="https://w3id.org/pragmata/objects/kitchen" uri="objects/kitchen.ttl"/>
    <uri id="objects-pick_and_place" name="https://w3id.org/pragmata/objects/pick_and_place" uri="objects/pick_and_place.ttl"/>
    <uri id="objects-tamp" name="https://w3id.org/pragmata/objects/tamp" uri="objects/tamp.ttl"/>
    <uri id="objects-tools" name="https://w3id.org/pragmata/objects/tools" uri="objects/tools.ttl"/>
    <uri id="objects-ycb" name="https://w3id.org/pragmata/objects/ycb" uri="objects/ycb.ttl"/>
    <uri id="values" name="https://w3id.org/pragmata/values" uri="values.ttl"/>
    <uri id="substitution" name="https://w3id.org/pragmata/substitution" uri="substitution.ttl"/>
    <uri id="objects-knock" name="https://w3id.org/pragmata/objects/knock" uri="objects/knock.ttl"/>
    <uri id="objects-pour" name="https://w3id.org/pragmata/objects/pour" uri="objects/pour.ttl"/>
    <uri id="objects-mug" name="https://w3id.org/pragmata/objects/mug" uri="objects/mug.ttl"/>
    <uri id="objects-rooms" name="https://w3id.org/pragmata/objects/rooms" uri="objects/rooms.ttl"/>
</catalog>
