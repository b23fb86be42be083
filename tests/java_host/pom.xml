<?xml version="1.0" encoding="UTF-8"?>
<!-- The Java FMI host of the tests: only its dependencies are used (mvn dependency:copy-dependencies). -->
<project xmlns="http://maven.apache.org/POM/4.0.0">
  <modelVersion>4.0.0</modelVersion>
  <groupId>org.phantom-cosim.tests</groupId>
  <artifactId>java-host</artifactId>
  <version>1</version>
  <dependencies>
    <dependency>
      <groupId>info.laht.fmi4j</groupId>
      <artifactId>fmi-import</artifactId>
      <version>0.38.0</version>
    </dependency>
  </dependencies>
</project>
